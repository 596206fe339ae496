#include "replay.hpp"

#include <fmt/format.h>

#include <cmath>
#include <memory>

#include "app/servo_loop.hpp"
#include "hostlib/param_units.hpp"
#include "twin_loop.hpp"

namespace hddservo::replay {

std::vector<std::int32_t> adc_counts_from(const hostlib::CsvTable& input, const params::ParamSet& set) {
  std::vector<std::int32_t> counts;
  counts.reserve(input.rows.size());
  if (input.has_column("adc_counts")) {
    const std::size_t c = input.column("adc_counts");
    for (std::size_t i = 0; i < input.rows.size(); ++i) {
      const double v = input.rows[i][c];
      if (v != std::floor(v) || v < INT32_MIN || v > INT32_MAX)
        throw hostlib::CsvError(fmt::format("{}:{}: adc_counts: {} is not an integer count", input.source, input.line_numbers[i], v));
      counts.push_back(static_cast<std::int32_t>(v));
    }
    return counts;
  }
  if (!input.has_column("x_um"))
    throw hostlib::CsvError(fmt::format("{}:1: needs an 'adc_counts' or an 'x_um' column", input.source));
  const std::size_t c = input.column("x_um");
  const double um_per_count = twin::param<params::ParamId::ldv_sensitivity>(set) * 10.0 / 32768.0;
  for (const auto& row : input.rows) {
    const double n = std::round(row[c] / um_per_count);
    counts.push_back(static_cast<std::int32_t>(std::clamp(n, -2147483648.0, 2147483647.0)));
  }
  return counts;
}

ReplayResult run_replay(const params::ParamSet& set, const std::vector<std::int32_t>& counts, const ReplayOptions& options) {
  auto loop = std::make_unique<app::ServoLoop>();
  if (const params::SetCheck check = loop->stage(set); !check.ok())
    throw std::runtime_error(fmt::format("parameter {}: {}", hostlib::info(check.bad_index).name, params::to_string(check.status)));
  twin::TwinLoop twin(set);

  ReplayResult result;
  result.columns = {"k", "t_s", "adc_counts", "x_um", "v_um_s", "x_d_um", "dx_d_um_s", "ddx_d_um_s2", "e_um", "r_um_s",
                    "u_V", "dac_counts", "sigma_hat_Vs_um", "m_hat_Vs2_um", "phi_hat_V", "w_hat_norm_V", "generation", "faults"};
  if (options.with_twin) result.columns.insert(result.columns.end(), {"twin_u_V", "twin_sigma_hat", "twin_m_hat", "twin_phi_hat"});
  const int nodes = set.get<params::ParamId::rbf_nx>() * set.get<params::ParamId::rbf_nv>();
  double sum_e2 = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    const std::int16_t dac = loop->step(counts[k]);
    const app::SampleRecord& s = loop->last();
    const auto& est = loop->nn().estimates();
    double w2 = 0;
    for (int n = 0; n < nodes; ++n) w2 += std::pow(std::ldexp(static_cast<double>(est.w_hat(static_cast<std::size_t>(n)).raw), -59), 2);
    const double e_um = std::ldexp(s.e.raw, -24);
    sum_e2 += e_um * e_um;
    if (s.adc_counts >= 32767 || s.adc_counts <= -32768) ++result.over_range_samples;
    std::vector<double> row = {static_cast<double>(k), static_cast<double>(k) * 1e-4, static_cast<double>(s.adc_counts),
                               std::ldexp(s.x.raw, -24), std::ldexp(s.v.raw, -14), std::ldexp(s.ref.x_d.raw, -24),
                               std::ldexp(s.ref.dx_d.raw, -14), std::ldexp(s.ref.ddx_d.raw, -2), e_um,
                               std::ldexp(s.r.raw, -14), std::ldexp(s.u.raw, -27), static_cast<double>(dac),
                               std::ldexp(static_cast<double>(est.sigma_hat.raw), -70), std::ldexp(static_cast<double>(est.m_hat.raw), -83),
                               std::ldexp(static_cast<double>(est.phi_hat.raw), -59), std::sqrt(w2),
                               static_cast<double>(s.generation), static_cast<double>(s.faults)};
    if (options.with_twin) {
      const twin::TwinSample t = twin.step(counts[k]);
      result.max_twin_difference_V = std::max(result.max_twin_difference_V, std::abs(t.u_V - row[10]));
      row.insert(row.end(), {t.u_V, twin.estimates().sigma_hat, twin.estimates().m_hat, twin.estimates().phi_hat});
    }
    result.rows.push_back(std::move(row));
  }
  result.rms_error_um = counts.empty() ? 0 : std::sqrt(sum_e2 / static_cast<double>(counts.size()));
  return result;
}

std::string to_csv(const ReplayResult& result) {
  std::string out;
  for (std::size_t j = 0; j < result.columns.size(); ++j) out += (j ? "," : "") + result.columns[j];
  out += '\n';
  for (const auto& row : result.rows) {
    for (std::size_t j = 0; j < row.size(); ++j) out += fmt::format("{}{:.10g}", j ? "," : "", row[j]);
    out += '\n';
  }
  return out;
}

}  // namespace hddservo::replay
