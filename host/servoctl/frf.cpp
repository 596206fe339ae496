// servoctl frf: the loop of a running drive measured over CAN (docs/frf.md). Per frequency of a
// stepped sine: inject_kind = sine, inject_freq, inject_amplitude committed as one set (through the
// write lock), a capture of e, u and d of settle + window samples, the settling part dropped, the
// window analysed (loop/loop_frf.hpp, the same code as hddsim closed-loop --inject). Then
// bisections around the crossings, injection off, the crossover and margins printed, CSV and Bode
// PNG written. Refuses clearly on a locked drive, a latched fault, the controller off.
#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "commands.hpp"
#include "hostlib/output_file.hpp"
#include "loop/inject_run.hpp"
#include "loop/loop_frf.hpp"
#include "telemetry_cli.hpp"

namespace servoctl {
namespace {

using protocol::Signal;

// The drive's refusal of the injection commit, in words.
[[noreturn]] void explain(const Refused& r) {
  const std::string what = r.what();
  if (what.find(std::string(params::to_string(params::ParamStatus::locked))) != std::string::npos)
    throw Refused("frf: refused: the drive is locked (servoctl unlock first); nothing applied");
  if (what.find("inject_kind") != std::string::npos &&
      what.find(std::string(params::to_string(params::ParamStatus::wrong_state))) != std::string::npos)
    throw Refused(
        "frf: refused: the drive has a latched fault (its HEARTBEAT names it; no command clears it over CAN: restart "
        "the drive); nothing applied");
  if (what.find("inject_kind") != std::string::npos)
    throw Refused("frf: refused: the drive's controller is off (servoctl mode start pid|nn first); nothing applied");
  if (what.find("inject_amplitude") != std::string::npos)
    throw Refused(fmt::format("frf: refused: the amplitude is above half the drive's DAC range ({})", what));
  throw;
}

// Refusals before anything is sent that changes the drive: a locked drive, the controller off, a
// moving reference (the error would carry the reference's response, not only the injection's).
// A latched fault is the drive's own refusal of the first commit (explain()).
void preflight(Drive& drive) {
  const auto state = drive.ask({ParamCommand::state, 0, protocol::kStateGeneral, 0, 0});
  if (state.status == params::ParamStatus::ok && (state.arg & protocol::kStateWriteLock) &&
      !(state.arg & protocol::kStateUnlocked))
    throw Refused("frf: refused: the drive is locked (servoctl unlock --key-file KEY first); nothing applied");
  const auto read = [&](const char* name) {
    const auto& p = drive.find(name);
    return static_cast<std::int32_t>(Drive::ok(drive.ask({ParamCommand::read, 0, p.id, 0, 0}), "frf: read").data);
  };
  if (read("controller") == 0)
    throw Refused("frf: refused: the drive's controller is off (servoctl mode start pid|nn first); nothing applied");
  if (read("ref_type") != 0)
    throw Refused(
        "frf: refused: the drive's reference is not constant (ref_type): the error would carry the reference's "
        "response (servoctl mode reference constant first); nothing applied");
}

}  // namespace

void FrfCommand::add(CLI::App& app) {
  using hostlib::in_range;
  frf = app.add_subcommand("frf",
                           "measure the loop: stepped sine at the injection point, L S T P, margins (docs/frf.md)");
  frf->add_option("--out", out, "L, S, T, P and coherence per frequency (CSV)")
      ->required()
      ->check(hostlib::output_file());
  frf->add_option("--png", png, "Bode plot of L, S, T, P (gnuplot)")->check(hostlib::output_file());
  frf->add_option("--amplitude-v", amplitude_V, "amplitude of d up to the knee")->check(in_range(1e-6, 2.5, "V"));
  frf->add_option("--knee-hz", knee_Hz, "above this the amplitude grows as (f / knee)^2 (0: constant)")
      ->check(in_range(0, 5000, "Hz"));
  frf->add_option("--max-v", amplitude_max_V, "limit of the shaped amplitude")->check(in_range(1e-6, 2.5, "V"));
  frf->add_option("--fmin-hz", fmin_Hz, "lowest frequency")->check(in_range(1, 4999, "Hz"));
  frf->add_option("--fmax-hz", fmax_Hz, "highest frequency")->check(in_range(1, 4999, "Hz"));
  frf->add_option("--points", points, "log-spaced frequencies")->check(in_range(1, 1000));
  frf->add_option("--refine", refine, "bisections around the crossover, the -180 deg crossing, the peak of |S|")
      ->check(in_range(0, 10));
  frf->add_option("--settle-s", settle_s, "settling after each step (at least 5 periods)")->check(in_range(0, 10, "s"));
  frf->add_option("--measure-s", measure_s, "analysed window (at least 8 periods; the capture buffer limits it)")
      ->check(in_range(1e-3, 10, "s"));
  frf->add_option("--wait-s", wait_s, "how long one capture may take")->check(in_range(0.1, 3600, "s"));
  frf->add_option("--method", method,
                  "sine: stepped sine, a capture per frequency; chirp: the drive's periodic chirp fmin -> fmax, "
                  "H1 per DFT bin averaged over --periods")
      ->check(CLI::IsMember({"sine", "chirp"}));
  frf->add_option("--period-samples", period, "chirp: samples per period (the DFT's length: bins 1 / (period T))")
      ->check(in_range(64, 65535));
  frf->add_option("--periods", periods, "chirp: periods averaged (coherence needs 2 or more)")
      ->check(in_range(1, 1000));
  frf->add_option("--chirp-amplitude-v", chirp_amplitude_V, "chirp: amplitude of d (constant over the sweep)")
      ->check(in_range(1e-6, 2.5, "V"));
}

namespace {

// The series of a capture of e, u, d (slots in signal-id order), from sample `first` on.
void append_capture(const CaptureResult& got, std::uint32_t first, std::uint32_t samples, std::vector<double>& d,
                    std::vector<double>& u, std::vector<double>& e) {
  for (std::uint32_t i = first; i < samples; ++i) {
    e.push_back(std::ldexp(got.data->raw(i, 0), -24));
    u.push_back(std::ldexp(got.data->raw(i, 1), -27));
    d.push_back(std::ldexp(got.data->raw(i, 2), -27));
  }
}

// True when the last 20 samples of d are all zero: the drive stopped the injection.
bool injection_stopped(const std::vector<double>& d) {
  const std::size_t n = std::min<std::size_t>(d.size(), 20);
  std::size_t zeros = 0;
  for (std::size_t i = d.size() - n; i < d.size(); ++i) zeros += d[i] == 0;
  return zeros == n;
}

}  // namespace

std::vector<loop::FrfPoint> FrfCommand::chirp(Drive& drive, TelemetryLink& link, std::uint16_t mask,
                                              std::uint32_t capacity) {
  // The loop's settling after the commit (the chirp is periodic: no whole periods of f0 needed).
  const int settle = std::max(1, static_cast<int>(std::lround(settle_s * 1e4)));
  if (static_cast<std::uint32_t>(period) > capacity || static_cast<std::uint32_t>(settle + period) > capacity)
    throw Refused(fmt::format(
        "frf: a chirp period of {} samples after {} samples of settling does not fit the drive's capture buffer ({} "
        "samples of e, u, d): lower --period-samples",
        period, settle, capacity));
  try {
    stage_and_commit(drive,
                     {{"inject_kind", 3},
                      {"inject_chirp_f0", fmin_Hz},
                      {"inject_chirp_f1", fmax_Hz},
                      {"inject_chirp_period", period},
                      {"inject_amplitude", chirp_amplitude_V}},
                     "frf");
  } catch (const Refused& r) {
    explain(r);
  }
  std::vector<double> d, u, e;
  int got_periods = 0, captures = 0;
  while (got_periods < periods) {
    const std::uint32_t skip = captures == 0 ? static_cast<std::uint32_t>(settle) : 0;
    const std::uint32_t fit = (capacity - skip) / static_cast<std::uint32_t>(period);
    const auto take = std::min<std::uint32_t>(fit, static_cast<std::uint32_t>(periods - got_periods));
    CaptureRequest request;
    request.mask = mask;
    request.samples = static_cast<std::uint16_t>(skip + take * static_cast<std::uint32_t>(period));
    request.wait_s = wait_s;
    request.signals = "e,u,d";
    const CaptureResult got = capture_signals(link, request, "frf", false);
    if (got.missing) throw NoAnswer(fmt::format("frf: chirp: {} sample(s) of the capture lost", got.missing));
    append_capture(got, skip, request.samples, d, u, e);
    if (injection_stopped(d))
      throw Refused(fmt::format(
          "frf: chirp: the drive stopped the injection (saturation at {:.3g} V, a fault or the safe state): lower "
          "--chirp-amplitude-v",
          chirp_amplitude_V));
    ++captures;
    got_periods += static_cast<int>(take);
    fmt::print(stderr, "servoctl frf: chirp capture {}: {}/{} periods of {} samples\n", captures, got_periods, periods,
               period);
  }
  return loop::analyse_periodic(d, u, e, period, fmin_Hz, fmax_Hz);
}

bool FrfCommand::run(Drive& drive, const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout) {
  if (!frf->parsed()) return false;
  if (fmax_Hz < fmin_Hz)
    throw std::invalid_argument(fmt::format("--fmax-hz {} is below --fmin-hz {}", fmax_Hz, fmin_Hz));
  if (method == "chirp" && 1e4 / period > fmax_Hz - fmin_Hz)
    throw std::invalid_argument(
        fmt::format("--period-samples {}: its DFT bins ({:.4g} Hz) are wider than the chirp's band {}..{} Hz", period,
                    1e4 / period, fmin_Hz, fmax_Hz));
  preflight(drive);
  TelemetryLink link(bus, node, timeout);
  const std::uint16_t mask = static_cast<std::uint16_t>(
      (1u << static_cast<int>(Signal::e)) | (1u << static_cast<int>(Signal::u)) | (1u << static_cast<int>(Signal::d)));
  loop::InjectOptions shape;
  shape.amplitude_V = amplitude_V;
  shape.knee_Hz = knee_Hz;
  shape.amplitude_max_V = amplitude_max_V;
  std::uint32_t capacity = 0;  // samples of e, u, d the drive holds: asked once with a capture of 1
  int done = 0;
  const int planned = points;
  const auto measure = [&](double f_req) {
    const double f = loop::injection_frequency_Hz(f_req);
    const double a = loop::injection_amplitude_V(shape, f_req);
    try {
      stage_and_commit(drive, {{"inject_kind", 1}, {"inject_freq", f_req}, {"inject_amplitude", a}}, "frf");
    } catch (const Refused& r) {
      explain(r);
    }
    const int settle = loop::window_samples(f, settle_s, 5);
    int window = loop::window_samples(f, measure_s, 8);
    if (capacity != 0 && static_cast<std::uint32_t>(settle + window) > capacity)
      window = static_cast<int>(capacity) - settle;
    if (window < static_cast<int>(std::ceil(1e4 / f)))
      throw Refused(
          fmt::format("frf: {:.4g} Hz: one period after settling does not fit the drive's capture buffer "
                      "({} samples): raise --fmin-hz",
                      f, capacity));
    CaptureRequest request;
    request.mask = mask;
    request.samples = static_cast<std::uint16_t>(std::min(settle + window, 65535));
    request.wait_s = wait_s;
    request.signals = "e,u,d";
    const CaptureResult got = capture_signals(link, request, "frf", false);
    if (got.missing) throw NoAnswer(fmt::format("frf: {:.4g} Hz: {} sample(s) of the capture lost", f, got.missing));
    std::vector<double> d, u, e;
    append_capture(got, static_cast<std::uint32_t>(settle), request.samples, d, u, e);
    if (injection_stopped(d))
      throw Refused(
          fmt::format("frf: {:.4g} Hz: the drive stopped the injection (saturation at {:.3g} V, a fault or "
                      "the safe state): lower --amplitude-v / --max-v",
                      f, a));
    ++done;
    return loop::analyse_sine(d, u, e, f);
  };
  std::vector<loop::FrfPoint> pts;
  try {
    // The capacity: ask with one sample (ARM answers the capacity in its data).
    CaptureRequest one;
    one.mask = mask;
    one.samples = 1;
    one.signals = "e,u,d";
    capacity = capture_signals(link, one, "frf", false).capacity;
    if (method == "chirp") {
      fmt::print(stderr,
                 "servoctl frf: chirp {:.4g} -> {:.4g} Hz, {} V, period {} samples ({:.4g} Hz bins), {} periods, "
                 "capture of e,u,d: {} samples\n",
                 fmin_Hz, fmax_Hz, chirp_amplitude_V, period, 1e4 / period, periods, capacity);
      pts = chirp(drive, link, mask, capacity);
    } else {
      fmt::print(
          stderr,
          "servoctl frf: stepped sine {:.4g}..{:.4g} Hz, {} points (+ refinement), capture of e,u,d: {} samples\n",
          fmin_Hz, fmax_Hz, points, capacity);
      pts = loop::stepped_sine(
          loop::log_frequencies(fmin_Hz, fmax_Hz, points), measure, refine, [&](const loop::FrfPoint& p) {
            fmt::print(
                stderr,
                "servoctl frf: {}/{}{} {:8.2f} Hz  |L| {:7.2f} dB {:8.2f} deg  |S| {:6.2f} dB  coherence {:.3f}\n",
                done, planned, done > planned ? " (refining)" : "", p.f_Hz, 20 * std::log10(std::abs(p.L)),
                std::arg(p.L) * 180 / std::numbers::pi, 20 * std::log10(std::abs(p.S)), p.coherence());
          });
    }
  } catch (...) {
    try {
      stage_and_commit(drive, {{"inject_kind", 0}}, "frf (injection off)");
    } catch (...) {
    }
    throw;
  }
  stage_and_commit(drive, {{"inject_kind", 0}}, "frf (injection off)");
  const loop::FrfMargins m = loop::frf_margins(pts);
  fmt::print(
      "frf: {} points; crossover {:.2f} Hz, phase margin {:.2f} deg, gain margin {:.2f} dB at {:.1f} Hz, peak |S| "
      "{:.3f} ({:.2f} dB) at {:.1f} Hz\n",
      pts.size(), m.crossover_Hz, m.phase_margin_deg, m.gain_margin_dB, m.gain_margin_Hz, m.peak_sensitivity,
      20 * std::log10(m.peak_sensitivity), m.peak_sensitivity_Hz);
  const std::string title =
      method == "chirp"
          ? fmt::format("servoctl frf, node {}: chirp {} -> {} Hz, d = {} V, period {} samples, {} periods", node,
                        fmin_Hz, fmax_Hz, chirp_amplitude_V, period, periods)
          : fmt::format("servoctl frf, node {}: stepped sine, d = {} V (x (f/{} Hz)^2 above, <= {} V)", node,
                        amplitude_V, knee_Hz, amplitude_max_V);
  hostlib::write_file_atomically(out, loop::frf_csv(pts, title));
  fmt::print("frf: {} written\n", out);
  if (!png.empty()) {
    loop::write_bode_png(png, title, pts);
    fmt::print("frf: {} written\n", png);
  }
  return true;
}

}  // namespace servoctl
