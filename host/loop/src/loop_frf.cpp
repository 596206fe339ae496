#include "loop/loop_frf.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <unistd.h>

#include <unsupported/Eigen/FFT>

#include "hostlib/gnuplot.hpp"
#include "hostlib/output_file.hpp"

namespace hddservo::loop {
namespace {

using cd = std::complex<double>;

double db(cd z) { return 20.0 * std::log10(std::abs(z)); }
double deg(cd z) { return std::arg(z) * 180.0 / std::numbers::pi; }

double coherence(const std::vector<cd>& a, const std::vector<cd>& b) {
  cd cross{};
  double aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    cross += std::conj(a[i]) * b[i];
    aa += std::norm(a[i]);
    bb += std::norm(b[i]);
  }
  return aa > 0 && bb > 0 ? std::norm(cross) / (aa * bb) : 0.0;
}

// Sum over blocks of conj(A_b) B_b / sum |A_b|^2: the least-squares ratio B / A.
cd ratio(const std::vector<cd>& a, const std::vector<cd>& b) {
  cd cross{};
  double aa = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    cross += std::conj(a[i]) * b[i];
    aa += std::norm(a[i]);
  }
  return cross / aa;
}

double mean_abs(const std::vector<cd>& a) {
  double s = 0;
  for (const cd& z : a) s += std::abs(z);
  return s / static_cast<double>(a.size());
}

}  // namespace

int window_samples(double f_Hz, double min_s, int min_cycles, double T_s) {
  if (!(f_Hz > 0)) throw std::invalid_argument(fmt::format("window_samples: frequency {} Hz is not positive", f_Hz));
  const double cycles = std::max(static_cast<double>(min_cycles), std::ceil(min_s * f_Hz));
  return static_cast<int>(std::llround(cycles / (f_Hz * T_s)));
}

FrfPoint analyse_sine(const std::vector<double>& d, const std::vector<double>& u, const std::vector<double>& e,
                      double f_Hz, double T_s, int blocks) {
  const std::size_t n = d.size();
  if (u.size() != n || e.size() != n)
    throw std::invalid_argument(
        fmt::format("analyse_sine: series of different lengths (d {}, u {}, e {})", n, u.size(), e.size()));
  const double period_samples = 1.0 / (f_Hz * T_s);
  const int cycles = static_cast<int>(std::floor(static_cast<double>(n) / period_samples + 1e-9));
  if (cycles < 1)
    throw std::invalid_argument(fmt::format("analyse_sine: {} samples hold less than one period of {} Hz", n, f_Hz));
  blocks = std::clamp(blocks, 1, cycles);
  const int cycles_per_block = cycles / blocks;
  // The nearest whole sample to whole periods, never past the end of the window.
  const auto block_len = std::min(static_cast<std::size_t>(std::llround(cycles_per_block * period_samples)),
                                  n / static_cast<std::size_t>(blocks));
  std::vector<cd> D, U, E;
  const double w = 2.0 * std::numbers::pi * f_Hz * T_s;
  for (int b = 0; b < blocks; ++b) {
    const std::size_t first = static_cast<std::size_t>(b) * block_len;
    double md = 0, mu = 0, me = 0;
    for (std::size_t k = first; k < first + block_len; ++k) {
      md += d[k];
      mu += u[k];
      me += e[k];
    }
    const double inv = 1.0 / static_cast<double>(block_len);
    md *= inv;
    mu *= inv;
    me *= inv;
    cd sd{}, su{}, se{};
    for (std::size_t k = first; k < first + block_len; ++k) {
      // The basis at the absolute sample index: the blocks' phasors are comparable.
      const cd basis = std::polar(2.0 * inv, -w * static_cast<double>(k));
      sd += (d[k] - md) * basis;
      su += (u[k] - mu) * basis;
      se += (e[k] - me) * basis;
    }
    D.push_back(sd);
    U.push_back(su);
    E.push_back(se);
  }
  FrfPoint p;
  p.f_Hz = f_Hz;
  p.blocks = blocks;
  p.cycles = cycles_per_block * blocks;
  p.d_amplitude = mean_abs(D);
  if (!(p.d_amplitude > 0)) throw std::invalid_argument(fmt::format("analyse_sine: no injection at {} Hz", f_Hz));
  p.u_amplitude = mean_abs(U);
  p.e_amplitude = mean_abs(E);
  p.S = ratio(D, U);
  p.L = 1.0 / p.S - 1.0;
  p.T = 1.0 - p.S;
  p.P = ratio(D, E) / p.S;  // (E / D) / (U / D)
  p.coherence_u = coherence(D, U);
  p.coherence_e = coherence(D, E);
  return p;
}

std::vector<FrfPoint> analyse_periodic(const std::vector<double>& d, const std::vector<double>& u,
                                       const std::vector<double>& e, int period, double f_min_Hz, double f_max_Hz,
                                       double T_s) {
  const std::size_t n = d.size();
  if (u.size() != n || e.size() != n)
    throw std::invalid_argument(
        fmt::format("analyse_periodic: series of different lengths (d {}, u {}, e {})", n, u.size(), e.size()));
  if (period < 2) throw std::invalid_argument(fmt::format("analyse_periodic: period {} samples", period));
  const auto len = static_cast<std::size_t>(period);
  const std::size_t blocks = n / len;
  if (blocks < 1)
    throw std::invalid_argument(fmt::format("analyse_periodic: {} samples hold less than one period ({})", n, period));
  const double df = 1.0 / (static_cast<double>(period) * T_s);
  const auto k_lo = static_cast<std::size_t>(std::max(1.0, std::ceil(f_min_Hz / df - 1e-9)));
  const auto k_hi = static_cast<std::size_t>(std::min(static_cast<double>(len / 2), std::floor(f_max_Hz / df + 1e-9)));
  if (k_hi < k_lo)
    throw std::invalid_argument(
        fmt::format("analyse_periodic: no DFT bin of {} samples between {} and {} Hz", period, f_min_Hz, f_max_Hz));
  const std::size_t bins = k_hi - k_lo + 1;
  std::vector<cd> sdd(bins), sud(bins), sed(bins);
  std::vector<double> pdd(bins), puu(bins), pee(bins), ad(bins), au(bins), ae(bins);
  Eigen::FFT<double> fft;
  std::vector<double> seg(len);
  std::vector<cd> D, U, E;
  const auto transform = [&](const std::vector<double>& x, std::size_t first, std::vector<cd>& out) {
    std::copy(x.begin() + static_cast<std::ptrdiff_t>(first), x.begin() + static_cast<std::ptrdiff_t>(first + len),
              seg.begin());
    fft.fwd(out, seg);
  };
  const double scale = 2.0 / static_cast<double>(len);  // bin -> amplitude of a sinusoid
  for (std::size_t b = 0; b < blocks; ++b) {
    transform(d, b * len, D);
    transform(u, b * len, U);
    transform(e, b * len, E);
    for (std::size_t i = 0; i < bins; ++i) {
      const std::size_t k = k_lo + i;
      sdd[i] += std::norm(D[k]);
      sud[i] += U[k] * std::conj(D[k]);
      sed[i] += E[k] * std::conj(D[k]);
      puu[i] += std::norm(U[k]);
      pee[i] += std::norm(E[k]);
      ad[i] += scale * std::abs(D[k]);
      au[i] += scale * std::abs(U[k]);
      ae[i] += scale * std::abs(E[k]);
    }
  }
  std::vector<FrfPoint> out;
  out.reserve(bins);
  const double inv_blocks = 1.0 / static_cast<double>(blocks);
  for (std::size_t i = 0; i < bins; ++i) {
    const double dd = sdd[i].real();
    if (!(dd > 0))
      throw std::invalid_argument(
          fmt::format("analyse_periodic: no excitation at {} Hz", static_cast<double>(k_lo + i) * df));
    FrfPoint p;
    p.f_Hz = static_cast<double>(k_lo + i) * df;
    p.blocks = static_cast<int>(blocks);
    p.cycles = static_cast<int>(blocks);
    p.S = sud[i] / dd;
    p.L = 1.0 / p.S - 1.0;
    p.T = 1.0 - p.S;
    p.P = sed[i] / sud[i];
    p.coherence_u = puu[i] > 0 ? std::norm(sud[i]) / (dd * puu[i]) : 0.0;
    p.coherence_e = pee[i] > 0 ? std::norm(sed[i]) / (dd * pee[i]) : 0.0;
    p.d_amplitude = ad[i] * inv_blocks;
    p.u_amplitude = au[i] * inv_blocks;
    p.e_amplitude = ae[i] * inv_blocks;
    out.push_back(p);
  }
  return out;
}

FrfMargins frf_margins(const std::vector<FrfPoint>& all, double min_coherence) {
  std::vector<FrfPoint> pts;
  for (const FrfPoint& p : all)
    if (p.coherence() >= min_coherence) pts.push_back(p);
  std::sort(pts.begin(), pts.end(), [](const FrfPoint& a, const FrfPoint& b) { return a.f_Hz < b.f_Hz; });
  FrfMargins m;
  for (const FrfPoint& p : pts) {
    const double s = std::abs(p.S);
    if (s > m.peak_sensitivity) {
      m.peak_sensitivity = s;
      m.peak_sensitivity_Hz = p.f_Hz;
    }
  }
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const FrfPoint& a = pts[i - 1];
    const FrfPoint& b = pts[i];
    const double la = std::log(a.f_Hz), lb = std::log(b.f_Hz);
    const double ga = db(a.L), gb = db(b.L);
    // Phase of b unwrapped against a.
    const double pa = deg(a.L);
    double pb = deg(b.L);
    pb -= 360.0 * std::round((pb - pa) / 360.0);
    if ((ga >= 0) != (gb >= 0)) {
      const double t = ga / (ga - gb);
      const double fc = std::exp(la + t * (lb - la));
      double phase = pa + t * (pb - pa);
      phase -= 360.0 * std::round(phase / 360.0);  // (-180, 180]
      m.crossover_Hz = std::max(m.crossover_Hz, fc);
      m.phase_margin_deg = std::min(m.phase_margin_deg, 180.0 - std::abs(phase));
    }
    // -180 deg crossing: Im L changes sign with Re L < 0.
    if ((a.L.imag() >= 0) != (b.L.imag() >= 0) && (a.L.real() < 0 || b.L.real() < 0)) {
      // Where the (unwrapped) phase passes the odd multiple of 180 deg between pa and pb.
      const double target = 180.0 * (2.0 * std::round((pa + pb) / 2.0 / 360.0 - 0.5) + 1.0);
      const double t = std::abs(pb - pa) > 1e-12 ? std::clamp((target - pa) / (pb - pa), 0.0, 1.0) : 0.5;
      const double g = ga + t * (gb - ga);
      if (g < 0 && -g < m.gain_margin_dB) {
        m.gain_margin_dB = -g;
        m.gain_margin_Hz = std::exp(la + t * (lb - la));
      }
    }
  }
  return m;
}

std::vector<double> log_frequencies(double f_min_Hz, double f_max_Hz, int points) {
  if (!(f_min_Hz > 0) || !(f_max_Hz >= f_min_Hz) || points < 1)
    throw std::invalid_argument(
        fmt::format("frequencies: need 0 < fmin ({}) <= fmax ({}) and points >= 1 ({})", f_min_Hz, f_max_Hz, points));
  std::vector<double> f;
  for (int i = 0; i < points; ++i)
    f.push_back(points == 1 ? f_min_Hz
                            : f_min_Hz * std::pow(f_max_Hz / f_min_Hz, static_cast<double>(i) / (points - 1)));
  return f;
}

std::vector<FrfPoint> stepped_sine(const std::vector<double>& frequencies_Hz,
                                   const std::function<FrfPoint(double)>& measure, int refine,
                                   const std::function<void(const FrfPoint&)>& progress) {
  std::vector<FrfPoint> pts;
  const auto take = [&](double f) {
    pts.push_back(measure(f));
    if (progress) progress(pts.back());
  };
  for (double f : frequencies_Hz) take(f);
  const auto by_f = [](const FrfPoint& a, const FrfPoint& b) { return a.f_Hz < b.f_Hz; };
  std::sort(pts.begin(), pts.end(), by_f);
  // Bisection around the crossings: each round halves (in log f) every bracket that holds one.
  for (int round = 0; round < refine; ++round) {
    std::vector<double> extra;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const FrfPoint& a = pts[i - 1];
      const FrfPoint& b = pts[i];
      const bool gain_cross = (std::abs(a.L) >= 1) != (std::abs(b.L) >= 1);
      const bool phase_cross = (a.L.imag() >= 0) != (b.L.imag() >= 0) && (a.L.real() < 0 || b.L.real() < 0);
      if (gain_cross || phase_cross) extra.push_back(std::sqrt(a.f_Hz * b.f_Hz));
    }
    // And on both sides of the largest |S|, for the peak sensitivity.
    std::size_t peak = 0;
    for (std::size_t i = 1; i < pts.size(); ++i)
      if (std::abs(pts[i].S) > std::abs(pts[peak].S)) peak = i;
    if (peak > 0) extra.push_back(std::sqrt(pts[peak - 1].f_Hz * pts[peak].f_Hz));
    if (peak + 1 < pts.size()) extra.push_back(std::sqrt(pts[peak].f_Hz * pts[peak + 1].f_Hz));
    std::sort(extra.begin(), extra.end());
    extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
    if (extra.empty()) break;
    for (double f : extra) take(f);
    std::sort(pts.begin(), pts.end(), by_f);
  }
  return pts;
}

std::string frf_csv(const std::vector<FrfPoint>& points, const std::string& comment) {
  std::string out;
  if (!comment.empty()) out += "# " + comment + "\n";
  out +=
      "f_Hz,L_dB,L_deg,S_dB,S_deg,T_dB,T_deg,P_dB,P_deg,coherence_u,coherence_e,d_amplitude,u_amplitude,e_amplitude_um,"
      "cycles,blocks\n";
  for (const FrfPoint& p : points)
    out += fmt::format(
        "{:.10g},{:.6f},{:.4f},{:.6f},{:.4f},{:.6f},{:.4f},{:.6f},{:.4f},{:.6f},{:.6f},{:.6g},{:.6g},{:.6g},{},{}\n",
        p.f_Hz, db(p.L), deg(p.L), db(p.S), deg(p.S), db(p.T), deg(p.T), db(p.P), deg(p.P), p.coherence_u,
        p.coherence_e, p.d_amplitude, p.u_amplitude, p.e_amplitude, p.cycles, p.blocks);
  return out;
}

void write_bode_png(const std::string& path, const std::string& title, const std::vector<FrfPoint>& measured,
                    const std::vector<FrfPoint>& model) {
  write_bode_png_series(path, title, {{"measured", measured}}, model);
}

void write_bode_png_series(const std::string& path, const std::string& title,
                           const std::vector<std::pair<std::string, std::vector<FrfPoint>>>& series,
                           const std::vector<FrfPoint>& model) {
  using hostlib::gnuplot_quote;
  char data_path[] = "/tmp/hddservo-bode-XXXXXX";
  const int fd = ::mkstemp(data_path);
  if (fd < 0) throw std::runtime_error("bode: cannot create a temporary data file");
  ::close(fd);
  {
    std::ofstream data(data_path);
    const auto block = [&](const std::vector<FrfPoint>& pts) {
      for (const FrfPoint& p : pts)
        data << fmt::format("{:.10g} {:.6f} {:.4f} {:.6f} {:.4f} {:.6f} {:.4f} {:.6f} {:.4f} {:.6f}\n", p.f_Hz, db(p.L),
                            deg(p.L), db(p.S), deg(p.S), db(p.T), deg(p.T), db(p.P), deg(p.P), p.coherence());
      data << "\n\n";
    };
    for (const auto& s : series) block(s.second);
    if (!model.empty()) block(model);
  }
  hostlib::AtomicFile png(path);
  std::ostringstream g;
  const std::string dp = gnuplot_quote(data_path);
  g << "set terminal pngcairo size 1400,1000 font 'Sans,10'\n"
    << "set output " << gnuplot_quote(png.temporary_path().string()) << "\n"
    << "set multiplot layout 2,2 title " << gnuplot_quote(title) << "\n"
    << "set logscale x\nset grid xtics mxtics ytics\nset format x '%g'\nset key bottom left\n";
  const std::size_t model_index = series.size();
  const char* names[] = {"open loop L", "sensitivity S", "complementary T", "plant P (delay included, um/V)"};
  for (int q = 0; q < 4; ++q) {
    const int gain_col = 2 + 2 * q;
    g << "set title " << gnuplot_quote(names[q]) << "\nset ylabel 'gain (dB)'\nset y2label 'phase (deg)'\n"
      << "set ytics nomirror\nset y2tics\nset xlabel 'frequency (Hz)'\nplot ";
    for (std::size_t i = 0; i < series.size(); ++i)
      g << dp << " index " << i << " using 1:" << gain_col << " with linespoints pt 7 ps 0.5 title "
        << gnuplot_quote("|.| " + series[i].first) << ", " << dp << " index " << i << " using 1:" << gain_col + 1
        << " axes x1y2 with linespoints pt 6 ps 0.5 dt 2 title " << gnuplot_quote("phase " + series[i].first) << ", ";
    if (!model.empty())
      g << dp << " index " << model_index << " using 1:" << gain_col
        << " with lines lw 1.5 lc rgb 'black' title '|.| model', " << dp << " index " << model_index
        << " using 1:" << gain_col + 1 << " axes x1y2 with lines lw 1 dt 3 lc rgb 'black' title 'phase model', ";
    g << "1/0 notitle\n";
  }
  g << "unset multiplot\n";
  try {
    hostlib::run_gnuplot(g.str());
  } catch (...) {
    ::unlink(data_path);
    throw;
  }
  ::unlink(data_path);
  png.commit_external();
}

}  // namespace hddservo::loop
