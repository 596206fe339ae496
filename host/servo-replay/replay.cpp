#include "replay.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "app/servo_loop.hpp"
#include "hostlib/param_units.hpp"
#include "twin_loop.hpp"

namespace hddservo::replay {
namespace {
constexpr double kAdcMin = -32768, kAdcMax = 32767;  // the 16-bit ADC's codes
}  // namespace

std::vector<std::int32_t> adc_counts_from(const hostlib::CsvTable& input, const params::ParamSet& set) {
  std::vector<std::int32_t> counts;
  counts.reserve(input.rows.size());
  if (input.has_column("adc_counts")) {
    const std::size_t c = input.column("adc_counts");
    for (std::size_t i = 0; i < input.rows.size(); ++i) {
      const double v = input.rows[i][c];
      if (v != std::floor(v))
        throw hostlib::CsvError(
            fmt::format("{}:{}: adc_counts: {} is not an integer count", input.source, input.line_numbers[i], v));
      if (v < kAdcMin || v > kAdcMax)
        throw hostlib::CsvError(fmt::format("{}:{}: adc_counts: {} is outside the 16-bit ADC's range [{}, {}]",
                                            input.source, input.line_numbers[i], v, kAdcMin, kAdcMax));
      counts.push_back(static_cast<std::int32_t>(v));
    }
    return counts;
  }
  if (!input.has_column("x_um"))
    throw hostlib::CsvError(fmt::format("{}:1: needs an 'adc_counts' or an 'x_um' column", input.source));
  const std::size_t c = input.column("x_um");
  const double um_per_count = twin::param<params::ParamId::ldv_sensitivity>(set) * 10.0 / 32768.0;
  for (const auto& row : input.rows)
    counts.push_back(static_cast<std::int32_t>(std::clamp(std::round(row[c] / um_per_count), kAdcMin, kAdcMax)));
  return counts;
}

ReplayResult run_replay(const params::ParamSet& set, const std::vector<std::int32_t>& counts,
                        const ReplayOptions& options) {
  auto loop = std::make_unique<app::ServoLoop>();
  if (const params::SetCheck check = loop->stage(set); !check.ok())
    throw std::runtime_error(
        fmt::format("parameter {}: {}", hostlib::info(check.bad_index).name, params::to_string(check.status)));
  twin::TwinLoop twin(set);

  ReplayResult result;
  result.samples.reserve(counts.size());
  const int nodes = set.get<params::ParamId::rbf_nx>() * set.get<params::ParamId::rbf_nv>();
  double sum_e2 = 0;
  for (const std::int32_t c : counts) {
    (void)loop->step(c);
    const loop::FirmwareSample f = loop::firmware_sample(*loop, nodes);
    const double e_um = std::ldexp(f.record.e.raw, -24);
    sum_e2 += e_um * e_um;
    if (f.record.adc_counts >= 32767 || f.record.adc_counts <= -32768) ++result.over_range_samples;
    if (options.with_twin) {
      const twin::TwinSample t = twin.step(c);
      result.max_twin_difference_V =
          std::max(result.max_twin_difference_V, std::abs(t.u_V - std::ldexp(f.record.u.raw, -27)));
      result.twin.push_back({t.u_V, twin.estimates().sigma_hat, twin.estimates().m_hat, twin.estimates().phi_hat});
    }
    result.samples.push_back(f);
  }
  result.rms_error_um = counts.empty() ? 0 : std::sqrt(sum_e2 / static_cast<double>(counts.size()));
  return result;
}

std::string to_csv(const ReplayResult& result) {
  const bool twin = !result.twin.empty();
  std::string out = loop::firmware_csv_header();
  if (twin) out += ",twin_u_V,twin_sigma_hat_V_s_per_um,twin_m_hat_V_s2_per_um,twin_phi_hat_V";
  out += '\n';
  for (std::size_t k = 0; k < result.samples.size(); ++k) {
    out += loop::firmware_csv_row(result.samples[k]);
    if (twin) {
      const auto& t = result.twin[k];
      out += fmt::format(",{:.17g},{:.17g},{:.17g},{:.17g}", t.u_V, t.sigma_hat, t.m_hat, t.phi_hat);
    }
    out += '\n';
  }
  return out;
}

std::string parameter_table() {
  const auto defaults = params::default_params();
  std::string out = fmt::format("{:<22} {:<8} {:<12} {:<24} {}\n", "name", "unit", "default", "range", "meaning");
  for (std::size_t i = 0; i < params::kParamCount; ++i) {
    const auto& p = hostlib::info(i);
    const bool is_enum = (p.flags & params::kFlagEnum) != 0;
    const std::string range =
        is_enum ? hostlib::enum_choices(i)
                : fmt::format("[{:.6g}, {:.6g}]", hostlib::to_user(i, p.min_raw), hostlib::to_user(i, p.max_raw));
    const std::string def =
        is_enum ? hostlib::enum_name(i, defaults.raw[i]) : fmt::format("{:.7g}", hostlib::to_user(i, defaults.raw[i]));
    out += fmt::format("{:<22} {:<8} {:<12} {:<24} {}{}\n", p.name, p.unit.empty() ? "-" : p.unit, def, range, p.help,
                       (p.flags & params::kFlagStopToChange) ? " (changed only while stopped)" : "");
  }
  return out;
}

}  // namespace hddservo::replay
