#include "hostlib/param_file.hpp"

#include <fmt/format.h>

#include <cctype>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "app/loop_config.hpp"
#include "params/scenarios.hpp"
#include "hostlib/param_units.hpp"

namespace hddservo::hostlib {

params::ParamSet parse_param_text(std::string_view text, const std::string& source_name, const params::ParamSet& base) {
  toml::table table;
  try {
    table = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw ParamFileError(fmt::format("{}:{}: {}", source_name, e.source().begin.line, e.description()));
  }
  params::ParamSet set = base;
  for (const auto& [key, node] : table) {
    const auto line = node.source().begin.line;
    const auto where = fmt::format("{}:{}", source_name, line);
    std::string error;
    const auto index = find_param(key.str(), error);
    if (!index) throw ParamFileError(fmt::format("{}: {}", where, error));
    const auto& p = info(*index);
    double value = 0;
    if (const auto* s = node.as_string()) {
      const auto e = (p.flags & params::kFlagEnum) ? enum_value(*index, s->get()) : std::nullopt;
      if (!e)
        throw ParamFileError(fmt::format("{}: {}: '{}' is not a valid choice ({})", where, p.name, s->get(), p.help));
      value = *e;
    } else if (const auto* i = node.as_integer()) {
      value = static_cast<double>(i->get());
    } else if (const auto* f = node.as_floating_point()) {
      value = f->get();
    } else {
      throw ParamFileError(
          fmt::format("{}: {}: expected a number{}", where, p.name, (p.flags & params::kFlagEnum) ? " or a name" : ""));
    }
    const RawOrError raw = from_user(*index, value);
    if (!raw.raw) throw ParamFileError(fmt::format("{}: {}", where, raw.error));
    set.raw[*index] = *raw.raw;
  }
  app::LoopConfig config;
  const params::SetCheck check = app::derive_loop_config(set, config);
  if (!check.ok()) {
    const auto* node = table.get(info(check.bad_index).name);
    const auto line = node ? node->source().begin.line : 0;
    throw ParamFileError(fmt::format("{}:{}: {}: {} (the set as a whole: see docs/control.md on stability limits)",
                                     source_name, line, info(check.bad_index).name, params::to_string(check.status)));
  }
  return set;
}

params::ParamSet load_param_file(const std::filesystem::path& path, const params::ParamSet& base) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParamFileError(fmt::format("{}: cannot open parameter file", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  return parse_param_text(text.str(), path.string(), base);
}

params::ParamSet apply_settings(const params::ParamSet& base, const std::vector<std::string>& name_eq_value) {
  if (name_eq_value.empty()) return base;
  std::string text;
  for (const auto& s : name_eq_value) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw ParamFileError(fmt::format("--set {}: expected NAME=VALUE", s));
    const std::string value = s.substr(eq + 1);
    const bool numeric = !value.empty() && (std::isdigit(static_cast<unsigned char>(value[0])) || value[0] == '-' ||
                                            value[0] == '+' || value[0] == '.');
    text += fmt::format("{} = {}\n", s.substr(0, eq), numeric ? value : "\"" + value + "\"");
  }
  return parse_param_text(text, "command line", base);
}

params::ParamSet apply_scenario_name(const params::ParamSet& base, const std::string& scenario) {
  const auto s = params::scenario_from_name(scenario);
  if (!s) {
    std::string known;
    for (const auto& info : params::kScenarios) known += fmt::format("{}{}", known.empty() ? "" : ", ", info.name);
    throw ParamFileError(fmt::format("--scenario: unknown '{}' ({})", scenario, known));
  }
  params::ParamSet set = base;
  params::apply_scenario(set, *s);
  return set;
}

std::string format_param_file(const params::ParamSet& set) {
  std::string out = "# hddservo parameter set (user units; see docs/scaling.md)\n";
  for (std::size_t i = 0; i < params::kParamCount; ++i) {
    const auto& p = info(i);
    const bool named = (p.flags & params::kFlagEnum) && enum_name(i, set.raw[i]) != std::to_string(set.raw[i]);
    const std::string value = named ? fmt::format("\"{}\"", enum_name(i, set.raw[i]))
                                    : fmt::format("{}", to_user(i, set.raw[i]));  // shortest exact round trip
    out += fmt::format("{:<22} = {:<14} # {}{}{} [{}, {}]\n", p.name, value, p.unit, p.unit.empty() ? "" : "; ", p.help,
                       format_value(i, p.min_raw), format_value(i, p.max_raw));
  }
  return out;
}

}  // namespace hddservo::hostlib
