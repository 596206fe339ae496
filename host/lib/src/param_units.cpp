#include "hostlib/param_units.hpp"

#include "hostlib/number.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <algorithm>
#include <utility>
#include <vector>

namespace hddservo::hostlib {
namespace {
using params::ParamId;

struct EnumName {
  ParamId id;
  std::int32_t value;
  std::string_view name;
};
constexpr std::array<EnumName, 13> kEnumNames{{
    {ParamId::controller, 0, "off"},
    {ParamId::controller, 1, "pid"},
    {ParamId::controller, 2, "nn"},
    {ParamId::controller, 3, "pid_ff"},
    {ParamId::controller, 4, "pid_dob"},
    {ParamId::ff_signal, 0, "r"},
    {ParamId::ff_signal, 1, "reference"},
    {ParamId::ref_type, 0, "constant"},
    {ParamId::ref_type, 1, "sine"},
    {ParamId::ref_type, 2, "square"},
    {ParamId::inject_kind, 0, "off"},
    {ParamId::inject_kind, 1, "sine"},
    {ParamId::inject_kind, 2, "prbs"},
}};

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}
}  // namespace

const params::ParamInfo& info(std::size_t index) { return params::kParamTable.at(index); }

double to_user(std::size_t index, std::int32_t raw) {
  return std::ldexp(static_cast<double>(raw), -info(index).frac_bits);
}

RawOrError from_user(std::size_t index, double value) {
  const auto& p = info(index);
  const auto describe_limits = [&] {
    return fmt::format("[{:.6g}, {:.6g}]{}{}", to_user(index, p.min_raw), to_user(index, p.max_raw),
                       p.unit.empty() ? "" : " ", p.unit);
  };
  if (!std::isfinite(value)) return {std::nullopt, fmt::format("{}: value is not a finite number", p.name)};
  const double scaled = std::round(std::ldexp(value, p.frac_bits));
  if ((p.flags & params::kFlagEnum) && scaled != std::ldexp(value, p.frac_bits))
    return {std::nullopt, fmt::format("{}: {} is not one of the integer choices ({})", p.name, value, p.help)};
  if (scaled < p.min_raw || scaled > p.max_raw)
    return {std::nullopt, fmt::format("{}: {:.6g} is outside {}", p.name, value, describe_limits())};
  return {static_cast<std::int32_t>(scaled), {}};
}

std::optional<std::int32_t> enum_value(std::size_t index, std::string_view name) {
  for (const auto& e : kEnumNames)
    if (e.id == info(index).id && e.name == name) return e.value;
  return std::nullopt;
}

std::string enum_name(std::size_t index, std::int32_t raw) {
  for (const auto& e : kEnumNames)
    if (e.id == info(index).id && e.value == raw) return std::string(e.name);
  return std::to_string(raw);
}

std::string enum_choices(std::size_t index) {
  std::string out;
  for (const auto& e : kEnumNames)
    if (e.id == info(index).id) out += fmt::format("{}{}", out.empty() ? "" : " | ", e.name);
  return out;
}

RawOrError parse_user_value(std::size_t index, std::string_view text) {
  const auto& p = info(index);
  if (p.flags & params::kFlagEnum)
    if (const auto e = enum_value(index, text)) return {*e, {}};
  const std::optional<double> v = parse_number(text);
  if (!v) {
    if (p.flags & params::kFlagEnum)
      return {std::nullopt, fmt::format("{}: '{}' is not one of its choices ({})", p.name, text, enum_choices(index))};
    return {std::nullopt, fmt::format("{}: '{}' is not a number", p.name, text)};
  }
  return from_user(index, *v);
}

std::string format_value(std::size_t index, std::int32_t raw) {
  const auto& p = info(index);
  if (p.flags & params::kFlagEnum) return enum_name(index, raw);
  return fmt::format("{:.7g}{}{}", to_user(index, raw), p.unit.empty() ? "" : " ", p.unit);
}

std::optional<std::size_t> find_param(std::string_view name, std::string& error) {
  if (auto i = params::index_of(name)) return i;
  std::string_view best;
  std::size_t best_distance = SIZE_MAX;
  for (const auto& p : params::kParamTable) {
    const std::size_t d = edit_distance(name, p.name);
    if (d < best_distance) {
      best_distance = d;
      best = p.name;
    }
  }
  error = fmt::format("unknown parameter '{}'{}", name,
                      best_distance <= 3 ? fmt::format(" (did you mean '{}'?)", best) : "");
  return std::nullopt;
}

}  // namespace hddservo::hostlib
