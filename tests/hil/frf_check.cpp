// The VM test's check of `servoctl frf` (vm_servoctl_frf, tests/hil/vm_frf.sh): the CSV and the
// printed crossover and margins of a measurement over vcan against the analytic discrete loop of
// margins.hpp for the same plant file (friction off) and the drive's default PID (the reference
// of tests/benchmark/test_loop_frf.cpp). Every point with coherence >= 0.9 must agree within
// 0.5 dB and 3 deg in L, S and P; crossover, gain margin and peak |S| within 2 %, the phase
// margin within 1 deg (issue 12). Optionally writes the Bode plot with the analytic curves.
//   frf_check PLANT_TOML FRF_CSV SERVOCTL_STDOUT [--png PNG] [--min-points N] [--quiet] [--title T]
// Exit 0 when everything agrees, 1 naming each disagreement, 2 on bad input.
#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "loop/inject_run.hpp"
#include "loop/loop_frf.hpp"
#include "loop/margins.hpp"
#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace {

using hddservo::loop::FrfPoint;

std::complex<double> from_db_deg(double db, double deg) {
  return std::polar(std::pow(10.0, db / 20), deg * std::numbers::pi / 180);
}
double db_error(std::complex<double> a, std::complex<double> b) { return 20 * std::log10(std::abs(a) / std::abs(b)); }
double deg_error(std::complex<double> a, std::complex<double> b) { return std::arg(a / b) * 180 / std::numbers::pi; }

std::vector<FrfPoint> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<FrfPoint> pts;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
    if (v.size() != 16) throw std::runtime_error(path + ": a row without 16 columns: " + line);
    FrfPoint p;
    p.f_Hz = v[0];
    p.L = from_db_deg(v[1], v[2]);
    p.S = from_db_deg(v[3], v[4]);
    p.T = from_db_deg(v[5], v[6]);
    p.P = from_db_deg(v[7], v[8]);
    p.coherence_u = v[9];
    p.coherence_e = v[10];
    p.d_amplitude = v[11];
    p.u_amplitude = v[12];
    p.e_amplitude = v[13];
    p.cycles = static_cast<int>(v[14]);
    p.blocks = static_cast<int>(v[15]);
    pts.push_back(p);
  }
  return pts;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hddservo;
  if (argc < 4) {
    std::fprintf(stderr, "usage: frf_check PLANT_TOML FRF_CSV SERVOCTL_STDOUT [--png PNG] [--min-points N]\n");
    return 2;
  }
  std::string png, title = "servoctl frf over vcan (VM): servo-fw + hil-plant, PID, friction off";
  int min_points = 8;
  bool quiet = false;  // no line per point (a chirp's 1220 bins)
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quiet") {
      quiet = true;
    } else if ((a == "--png" || a == "--min-points" || a == "--title") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (a == "--png") png = v;
      if (a == "--title") title = v;
      if (a == "--min-points") min_points = std::stoi(v);
    } else {
      std::fprintf(stderr, "frf_check: unknown option or missing value: %s\n", argv[i]);
      return 2;
    }
  }
  std::vector<FrfPoint> pts;
  double fc = 0, pm = 0, gm = 0, gm_f = 0, ms = 0;
  sim::PlantParams plant;
  try {
    plant = sim::load_plant(argv[1]);
    pts = read_csv(argv[2]);
    std::ifstream in(argv[3]);
    std::string line, found;
    while (std::getline(in, line))
      if (line.rfind("frf: ", 0) == 0 && line.find("crossover") != std::string::npos) found = line;
    int n = 0;
    if (found.empty() ||
        std::sscanf(
            found.c_str(),
            "frf: %d points; crossover %lf Hz, phase margin %lf deg, gain margin %lf dB at %lf Hz, peak |S| %lf", &n,
            &fc, &pm, &gm, &gm_f, &ms) != 6)
      throw std::runtime_error(std::string(argv[3]) + ": no 'frf: N points; crossover ...' line");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "frf_check: %s\n", e.what());
    return 2;
  }
  if (plant.friction.enabled) {
    std::fprintf(stderr, "frf_check: %s has the friction on: the analytic loop is the friction-free one\n", argv[1]);
    return 2;
  }
  params::ParamSet set = params::default_params();
  set.set<params::ParamId::controller>(1);
  const loop::LoopModel model = loop::loop_model(plant, set);
  int failures = 0, used = 0;
  double worst_db = 0, worst_deg = 0, min_coherence = 1;
  const auto check = [&](const char* what, double f, std::complex<double> m, std::complex<double> a) {
    const double e_db = db_error(m, a), e_deg = deg_error(m, a);
    worst_db = std::max(worst_db, std::abs(e_db));
    worst_deg = std::max(worst_deg, std::abs(e_deg));
    if (std::abs(e_db) > 0.5 || std::abs(e_deg) > 3) {
      std::printf("FAIL: %s at %.2f Hz: %+.3f dB %+.2f deg from the analytic loop (0.5 dB / 3 deg)\n", what, f, e_db,
                  e_deg);
      ++failures;
    }
  };
  for (const FrfPoint& p : pts) {
    const FrfPoint a = loop::model_point(model, p.f_Hz);
    if (!quiet)
      std::printf("  %8.2f Hz coherence %.4f  L %+6.3f dB %+6.2f deg  S %+6.3f dB %+6.2f deg  P %+6.3f dB %+6.2f deg\n",
                  p.f_Hz, p.coherence(), db_error(p.L, a.L), deg_error(p.L, a.L), db_error(p.S, a.S),
                  deg_error(p.S, a.S), db_error(p.P, a.P), deg_error(p.P, a.P));
    if (p.coherence() < 0.9) continue;
    ++used;
    min_coherence = std::min(min_coherence, p.coherence());
    check("L", p.f_Hz, p.L, a.L);
    check("S", p.f_Hz, p.S, a.S);
    check("P", p.f_Hz, p.P, a.P);
  }
  if (used < min_points) {
    std::printf("FAIL: %d points with coherence >= 0.9 of %zu (at least %d expected)\n", used, pts.size(), min_points);
    ++failures;
  }
  const loop::Margins am = loop::compute_margins(model);
  const auto near = [&](const char* what, double m, double a, double tol, const char* unit) {
    const bool ok = std::abs(m - a) <= tol;
    std::printf("%s %s: measured %.3f, analytic %.3f %s (tolerance %.3g)\n", ok ? "ok:  " : "FAIL:", what, m, a, unit,
                tol);
    failures += ok ? 0 : 1;
  };
  std::printf("%d of %zu points with coherence >= 0.9 (lowest %.4f); worst L, S, P deviation %.3f dB, %.2f deg\n", used,
              pts.size(), min_coherence, worst_db, worst_deg);
  near("crossover", fc, am.crossover_Hz, 0.02 * am.crossover_Hz, "Hz");
  near("phase margin", pm, am.phase_margin_deg, 1.0, "deg");
  near("gain margin", gm, am.gain_margin_dB, 0.02 * am.gain_margin_dB, "dB");
  near("peak |S|", ms, am.peak_sensitivity, 0.02 * am.peak_sensitivity, "");
  if (!png.empty()) {
    std::vector<FrfPoint> curve;
    for (double f :
         loop::log_frequencies(pts.empty() ? 20 : pts.front().f_Hz, pts.empty() ? 3000 : pts.back().f_Hz, 400))
      curve.push_back(loop::model_point(model, f));
    loop::write_bode_png(png, title, pts, curve);
    std::printf("%s written\n", png.c_str());
  }
  std::printf("%d failure(s)\n", failures);
  return failures == 0 ? 0 : 1;
}
