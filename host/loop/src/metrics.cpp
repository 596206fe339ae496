#include "loop/metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hddservo::loop {
namespace {
double um(std::int32_t q24) { return std::ldexp(q24, -24); }
}  // namespace

Metrics compute_metrics(const std::vector<FirmwareSample>& run, const MetricOptions& o) {
  Metrics m;
  constexpr double T = 1e-4;
  // Checked before the cast to an index: a negative transient would wrap around.
  if (!std::isfinite(o.transient_s) || o.transient_s < 0)
    throw std::invalid_argument(fmt::format("transient {} s: must be 0 s or more", o.transient_s));
  if (!(o.settle_band > 0 && o.settle_band <= 1))
    throw std::invalid_argument(fmt::format("settling band {}: must be a fraction in (0, 1]", o.settle_band));
  const double end_s = static_cast<double>(run.size()) * T;
  if (run.empty() || std::ceil(o.transient_s / T) >= static_cast<double>(run.size()))
    throw std::invalid_argument(
        fmt::format("transient {} s: not inside the run ({} samples, {:.4f} s): no samples left for the metrics",
                    o.transient_s, run.size(), end_s));
  const auto first = static_cast<std::size_t>(std::ceil(o.transient_s / T));
  double sum_e2 = 0, sum_u2 = 0;
  for (std::size_t k = first; k < run.size(); ++k) {
    const auto& s = run[k].record;
    const double e = um(s.e.raw), u = std::ldexp(s.u.raw, -27);
    sum_e2 += e * e;
    sum_u2 += u * u;
    m.peak_error_um = std::max(m.peak_error_um, std::abs(e));
    m.peak_command_V = std::max(m.peak_command_V, std::abs(u));
  }
  const double n = static_cast<double>(run.size() - first);
  if (n > 0) {
    m.rms_error_um = std::sqrt(sum_e2 / n);
    m.rms_command_V = std::sqrt(sum_u2 / n);
  }
  for (const auto& f : run) {
    m.max_abs_m_hat = std::max(m.max_abs_m_hat, std::abs(f.m_hat));
    m.max_abs_sigma_hat = std::max(m.max_abs_sigma_hat, std::abs(f.sigma_hat));
    m.max_abs_phi_hat = std::max(m.max_abs_phi_hat, std::abs(f.phi_hat));
    m.max_w_hat_norm = std::max(m.max_w_hat_norm, f.w_hat_norm);
  }
  if (!run.empty()) {
    m.final_sigma_hat = run.back().sigma_hat;
    m.final_m_hat = run.back().m_hat;
    m.final_phi_hat = run.back().phi_hat;
    m.final_w_hat_norm = run.back().w_hat_norm;
  }

  // Steps: each change of x_d starts one; it lasts until the next change (or the end of the run).
  std::vector<std::size_t> edges;
  for (std::size_t k = std::max<std::size_t>(first, 1); k < run.size(); ++k)
    if (run[k].record.ref.x_d.raw != run[k - 1].record.ref.x_d.raw) edges.push_back(k);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const std::size_t k0 = edges[i];
    const std::size_t k1 = i + 1 < edges.size() ? edges[i + 1] : run.size();
    if (k1 - k0 < 10) continue;
    const double before = um(run[k0 - 1].record.ref.x_d.raw), target = um(run[k0].record.ref.x_d.raw);
    const double size = target - before;
    if (std::abs(size) < 1e-9) continue;
    const double dir = size > 0 ? 1.0 : -1.0;
    double overshoot = 0;
    std::size_t last_outside = k0;
    bool ever_outside = false;
    for (std::size_t k = k0; k < k1; ++k) {
      const double x = um(run[k].record.x.raw);
      overshoot = std::max(overshoot, dir * (x - target));
      if (std::abs(x - target) > o.settle_band * std::abs(size)) {
        last_outside = k;
        ever_outside = true;
      }
    }
    // The mean over the end of the level averages the noise out: what is left is the offset the
    // law holds (friction, a missing integral action), not the disturbance.
    const std::size_t window = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(o.static_window_s / T)));
    const std::size_t w0 = k1 - std::min(window, k1 - k0);
    double sum_err = 0;
    for (std::size_t k = w0; k < k1; ++k) sum_err += um(run[k].record.x.raw) - target;
    const double offset = std::abs(sum_err / static_cast<double>(k1 - w0));
    m.static_offset_um_mean += offset;
    m.static_offset_um_worst = std::max(m.static_offset_um_worst, offset);
    const double overshoot_pct = 100.0 * overshoot / std::abs(size);
    const bool settled = last_outside + 1 < k1;
    const double settling_ms = (ever_outside ? static_cast<double>(last_outside + 1 - k0) : 0.0) * T * 1e3;
    ++m.steps;
    m.overshoot_pct_mean += overshoot_pct;
    m.overshoot_pct_worst = std::max(m.overshoot_pct_worst, overshoot_pct);
    m.settling_ms_mean += settling_ms;
    m.settling_ms_worst = std::max(m.settling_ms_worst, settling_ms);
    if (!settled) ++m.steps_not_settled;
  }
  if (m.steps > 0) {
    m.overshoot_pct_mean /= m.steps;
    m.settling_ms_mean /= m.steps;
    m.static_offset_um_mean /= m.steps;
  }
  return m;
}

}  // namespace hddservo::loop

#include <complex>
#include <numbers>

namespace hddservo::loop {
namespace {

void fft_in_place(std::vector<std::complex<double>>& a) {  // radix 2, size a power of two
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const std::complex<double> w = std::polar(1.0, -2.0 * std::numbers::pi / static_cast<double>(len));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> wk = 1.0;
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * wk;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        wk *= w;
      }
    }
  }
}

}  // namespace

double mean_square_above(const std::vector<double>& x, double f_Hz) {
  constexpr double T = 1e-4;
  std::size_t n = 1024;
  while (n > 16 && n > x.size()) n >>= 1;
  if (x.size() < n) return 0;
  std::vector<double> window(n);
  double sum_w2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    window[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n));
    sum_w2 += window[i] * window[i];
  }
  const auto k_lo = static_cast<std::size_t>(std::floor(f_Hz * static_cast<double>(n) * T)) + 1;  // first bin above f
  double total = 0;
  int segments = 0;
  std::vector<std::complex<double>> a(n);
  for (std::size_t start = 0; start + n <= x.size(); start += n / 2) {
    for (std::size_t i = 0; i < n; ++i) a[i] = x[start + i] * window[i];
    fft_in_place(a);
    double s = 0;
    for (std::size_t k = k_lo; k + k_lo <= n; ++k) s += std::norm(a[k]);  // both signs of frequency
    total += s / (static_cast<double>(n) * sum_w2);
    ++segments;
  }
  return total / segments;
}

WindowMetrics compute_window_metrics(const std::vector<FirmwareSample>& run, const WindowOptions& o,
                                     const std::vector<double>* head_um) {
  if (head_um != nullptr && head_um->size() != run.size())
    throw std::invalid_argument("the head's positions and the firmware view of a run differ in length");
  constexpr double T = 1e-4;
  WindowMetrics m;
  const std::size_t n = run.size();
  const auto window = std::min(n, static_cast<std::size_t>(std::llround(o.window_s / T)));
  const std::size_t first = n - window;
  m.window_s = static_cast<double>(window) * T;
  const auto e_um = [&](std::size_t k) { return um(run[k].record.e.raw); };
  const auto u_V = [&](std::size_t k) { return std::ldexp(run[k].record.u.raw, -27); };
  double sum_e = 0, sum_e2 = 0, sum_u2 = 0;
  std::size_t saturated = 0;
  std::vector<double> u(window);
  for (std::size_t k = first; k < n; ++k) {
    const double e = e_um(k), uk = u_V(k);
    sum_e += e;
    sum_e2 += e * e;
    sum_u2 += uk * uk;
    u[k - first] = uk;
    m.peak_error_um = std::max(m.peak_error_um, std::abs(e));
    m.peak_command_mV = std::max(m.peak_command_mV, 1e3 * std::abs(uk));
    saturated += std::abs(uk) >= o.u_max_V * (1 - 1e-4);
  }
  if (window > 0) {
    const double w = static_cast<double>(window);
    const double mean = sum_e / w;
    m.rms_error_um = std::sqrt(sum_e2 / w);
    m.mean_error_nm = 1e3 * mean;
    m.pes_3sigma_nm = 3e3 * std::sqrt(std::max(0.0, sum_e2 / w - mean * mean));
    m.pes_3sigma_pct_track = 0.1 * m.pes_3sigma_nm / o.track_pitch_um;
    m.rms_command_mV = 1e3 * std::sqrt(sum_u2 / w);
    m.command_hf_rms_mV = 1e3 * std::sqrt(mean_square_above(u, o.high_frequency_Hz));
    m.saturated_pct = 100.0 * static_cast<double>(saturated) / w;
  }
  // The paper's window, t in [0.5, 1] s.
  {
    const std::size_t a = std::min(n, static_cast<std::size_t>(5000)), b = std::min(n, static_cast<std::size_t>(10000));
    double s = 0;
    for (std::size_t k = a; k < b; ++k) s += e_um(k) * e_um(k);
    if (b > a) m.transient_rms_error_um = std::sqrt(s / static_cast<double>(b - a));
  }
  for (const auto& f : run) {
    m.max_abs_m_hat = std::max(m.max_abs_m_hat, std::abs(f.m_hat));
    m.max_abs_sigma_hat = std::max(m.max_abs_sigma_hat, std::abs(f.sigma_hat));
    m.max_abs_phi_hat = std::max(m.max_abs_phi_hat, std::abs(f.phi_hat));
    m.max_w_hat_norm = std::max(m.max_w_hat_norm, f.w_hat_norm);
    m.max_abs_c_hat = std::max(m.max_abs_c_hat, std::abs(f.c_hat));
    m.max_abs_theta_hat = std::max(m.max_abs_theta_hat, std::abs(f.theta_hat));
  }
  if (!run.empty()) {
    m.final_m_hat = run.back().m_hat;
    m.final_sigma_hat = run.back().sigma_hat;
    m.final_phi_hat = run.back().phi_hat;
    m.final_w_hat_norm = run.back().w_hat_norm;
    m.final_c_hat = run.back().c_hat;
    m.final_theta_hat = run.back().theta_hat;
  }
  // Levels: each change of x_d inside the window starts one, up to the next change; the last,
  // cut by the end of the run, only when it is as long as the others.
  std::vector<std::size_t> edges;
  for (std::size_t k = std::max<std::size_t>(first, 1); k < n; ++k)
    if (run[k].record.ref.x_d.raw != run[k - 1].record.ref.x_d.raw) edges.push_back(k);
  const auto tail_max = static_cast<std::size_t>(std::llround(o.level_tail_s / T));
  const auto hold = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(o.settle_hold_s / T)));
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const std::size_t k0 = edges[i];
    const std::size_t k1 = i + 1 < edges.size() ? edges[i + 1] : n;
    if (i + 1 == edges.size() && i > 0 && k1 - k0 < k0 - edges[i - 1]) continue;  // cut short by the end of the run
    const double target = um(run[k0].record.ref.x_d.raw), size = target - um(run[k0 - 1].record.ref.x_d.raw);
    const std::size_t tail = std::min(tail_max, (k1 - k0) / 5);
    if (k1 - k0 <= hold || tail == 0 || std::abs(size) < 1e-9) continue;
    const double dir = size > 0 ? 1.0 : -1.0;
    double overshoot = 0, head_overshoot = 0, tail_sum = 0;
    // Settled at the first sample from which |e| stays within the band for the hold time.
    std::size_t inside_from = k0, settled_at = k1;
    for (std::size_t k = k0; k < k1; ++k) {
      const double e = e_um(k);
      overshoot = std::max(overshoot, dir * e);
      if (head_um != nullptr) head_overshoot = std::max(head_overshoot, dir * ((*head_um)[k] - target));
      if (std::abs(e) > o.settle_band_um)
        inside_from = k + 1;
      else if (settled_at == k1 && k + 1 - inside_from >= hold)
        settled_at = inside_from;
      if (k >= k1 - tail) tail_sum += e;
    }
    const bool settled = settled_at < k1;
    const double settling_ms = static_cast<double>(settled_at - k0) * T * 1e3;
    const double offset_nm = 1e3 * std::abs(tail_sum / static_cast<double>(tail));
    ++m.steps;
    m.overshoot_pct_mean += 100.0 * overshoot / std::abs(size);
    m.overshoot_pct_worst = std::max(m.overshoot_pct_worst, 100.0 * overshoot / std::abs(size));
    m.overshoot_nm_worst = std::max(m.overshoot_nm_worst, 1e3 * overshoot);
    m.head_overshoot_nm_worst = std::max(m.head_overshoot_nm_worst, 1e3 * head_overshoot);
    m.settling_ms_mean += settling_ms;
    m.settling_ms_worst = std::max(m.settling_ms_worst, settling_ms);
    m.static_offset_nm_mean += offset_nm;
    m.static_offset_nm_worst = std::max(m.static_offset_nm_worst, offset_nm);
    if (!settled) ++m.steps_not_settled;
  }
  if (m.steps > 0) {
    m.overshoot_pct_mean /= m.steps;
    m.settling_ms_mean /= m.steps;
    m.static_offset_nm_mean /= m.steps;
  }
  return m;
}

}  // namespace hddservo::loop
