// Plant file reader and parameter validation.
#include "sim/params.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <toml++/toml.h>

#include "preset_text.hpp"

namespace hddservo::sim {
namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::runtime_error(where + ": " + what);
}

std::string describe(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// Reads one table of the file, remembering which keys were used so that unknown ones are errors.
class TableReader {
 public:
  TableReader(const toml::table& root, std::string table_name, std::string file)
      : table_name_(std::move(table_name)), file_(std::move(file)) {
    const toml::node* node = root.get(table_name_);
    if (node == nullptr) fail(file_, "missing table [" + table_name_ + "]");
    table_ = node->as_table();
    if (table_ == nullptr) fail(file_, "'" + table_name_ + "' must be a table");
  }
  TableReader(const toml::table& table, std::string table_name, std::string file, bool /*nested*/)
      : table_(&table), table_name_(std::move(table_name)), file_(std::move(file)) {}

  ~TableReader() = default;
  TableReader(const TableReader&) = delete;
  TableReader& operator=(const TableReader&) = delete;

  std::string qualified(const std::string& key) const { return table_name_ + "." + key; }

  const toml::node& node(const std::string& key) {
    used_.insert(key);
    const toml::node* found = table_->get(key);
    if (found == nullptr) fail(file_, "missing parameter '" + qualified(key) + "'");
    return *found;
  }
  bool has(const std::string& key) const { return table_->get(key) != nullptr; }

  double number(const std::string& key) {
    const toml::node& n = node(key);
    std::optional<double> value;
    if (n.is_floating_point()) value = n.as_floating_point()->get();
    if (n.is_integer()) value = static_cast<double>(n.as_integer()->get());
    if (!value) fail(file_, at(n) + "parameter '" + qualified(key) + "' must be a number");
    if (!std::isfinite(*value))
      fail(file_, at(n) + "parameter '" + qualified(key) + "' = " + describe(*value) + " is not finite");
    return *value;
  }
  bool boolean(const std::string& key) {
    const toml::node& n = node(key);
    if (!n.is_boolean()) fail(file_, at(n) + "parameter '" + qualified(key) + "' must be true or false");
    return n.as_boolean()->get();
  }
  std::int64_t integer(const std::string& key) {
    const toml::node& n = node(key);
    if (!n.is_integer()) fail(file_, at(n) + "parameter '" + qualified(key) + "' must be an integer");
    return n.as_integer()->get();
  }
  std::string string(const std::string& key) {
    const toml::node& n = node(key);
    if (!n.is_string()) fail(file_, at(n) + "parameter '" + qualified(key) + "' must be a string");
    return n.as_string()->get();
  }
  std::vector<double> numbers(const std::string& key) {
    const toml::node& n = node(key);
    const toml::array* array = n.as_array();
    if (array == nullptr) fail(file_, at(n) + "parameter '" + qualified(key) + "' must be an array of numbers");
    std::vector<double> values;
    for (std::size_t i = 0; i < array->size(); ++i) {
      const toml::node& item = *array->get(i);
      std::optional<double> value;
      if (item.is_floating_point()) value = item.as_floating_point()->get();
      if (item.is_integer()) value = static_cast<double>(item.as_integer()->get());
      const std::string name = qualified(key) + "[" + std::to_string(i) + "]";
      if (!value) fail(file_, at(item) + "parameter '" + name + "' must be a number");
      if (!std::isfinite(*value))
        fail(file_, at(item) + "parameter '" + name + "' = " + describe(*value) + " is not finite");
      values.push_back(*value);
    }
    return values;
  }
  const toml::array& array(const std::string& key) {
    const toml::node& n = node(key);
    if (!n.is_array()) fail(file_, at(n) + "parameter '" + qualified(key) + "' must be an array");
    return *n.as_array();
  }
  // Every key of the table must have been read.
  void reject_unknown() const {
    for (const auto& [key, value] : *table_) {
      const std::string name(key.str());
      if (!used_.contains(name)) fail(file_, at(value) + "unknown parameter '" + qualified(name) + "'");
    }
  }

 private:
  static std::string at(const toml::node& n) {
    const auto& begin = n.source().begin;
    if (begin.line == 0) return {};
    return "line " + std::to_string(begin.line) + ": ";
  }

  const toml::table* table_ = nullptr;
  std::string table_name_;
  std::string file_;
  std::set<std::string> used_;
};

void require(bool condition, const std::string& where, const std::string& what) {
  if (!condition) fail(where, what);
}
bool finite(double v) { return std::isfinite(v); }

void require_finite(double v, const std::string& where, const std::string& name) {
  require(finite(v), where, "parameter '" + name + "' = " + describe(v) + " is not finite");
}
void require_positive(double v, const std::string& where, const std::string& name) {
  require_finite(v, where, name);
  require(v > 0.0, where, "parameter '" + name + "' = " + describe(v) + " must be > 0");
}
void require_non_negative(double v, const std::string& where, const std::string& name) {
  require_finite(v, where, name);
  require(v >= 0.0, where, "parameter '" + name + "' = " + describe(v) + " must be >= 0");
}

}  // namespace

void validate(const PlantParams& p, const std::string& where) {
  require_positive(p.rigid.inverse_mass_um_per_V_s2, where, "rigid_body.inverse_m (1/m)");
  require_finite(p.rigid.initial_position_um, where, "rigid_body.initial_position_um");
  require_finite(p.rigid.initial_velocity_um_s, where, "rigid_body.initial_velocity_um_s");

  const FrictionParams& f = p.friction;
  // The friction numbers are checked even when friction is off: switching it on must not expose
  // a broken value later.
  require_positive(f.sigma0_V_per_um, where, "friction.sigma0");
  require_non_negative(f.sigma1_V_s_per_um, where, "friction.sigma1");
  require_non_negative(f.sigma2_V_s_per_um, where, "friction.sigma2");
  require_positive(f.fc_V, where, "friction.fc");
  require_positive(f.fs_V, where, "friction.fs");
  require(f.fs_V >= f.fc_V, where,
          "parameter 'friction.fs' = " + describe(f.fs_V) + " must be >= friction.fc = " + describe(f.fc_V) +
              " (static friction is not below Coulomb friction)");
  require_positive(f.dxs_um_s, where, "friction.dxs");
  require_finite(f.initial_z_um, where, "friction.initial_z");
  require_finite(f.change_at_s, where, "friction.change_at_s");
  require_positive(f.change_factor, where, "friction.change_factor");
  // Lemma 1: |z| <= 1/alpha_min = fs/sigma0 is invariant; a start outside it is not physical.
  require(std::abs(f.initial_z_um) <= f.fs_V / f.sigma0_V_per_um, where,
          "parameter 'friction.initial_z' = " + describe(f.initial_z_um) +
              " exceeds fs/sigma0 = " + describe(f.fs_V / f.sigma0_V_per_um) + " (Lemma 1 bound)");

  require(p.modes.modes.size() <= kMaxModes, where,
          "at most " + std::to_string(kMaxModes) + " modes are supported, got " + std::to_string(p.modes.modes.size()));
  for (std::size_t i = 0; i < p.modes.modes.size(); ++i) {
    const ModeParams& mode = p.modes.modes[i];
    const std::string name =
        "modes.mode[" + std::to_string(i) + "]" + (mode.name.empty() ? "" : " (" + mode.name + ")");
    for (int k = 0; k < 3; ++k) {
      require_finite(mode.numerator[static_cast<std::size_t>(k)], where,
                     name + ".numerator[" + std::to_string(k) + "]");
      require_finite(mode.denominator[static_cast<std::size_t>(k)], where,
                     name + ".denominator[" + std::to_string(k) + "]");
    }
    const auto& den = mode.denominator;
    // A mode is a damped resonance: den = a0 s^2 + a1 s + a2 with all coefficients of one sign.
    require(
        den[0] > 0.0 && den[1] > 0.0 && den[2] > 0.0, where,
        "parameter '" + name + ".denominator' must have positive coefficients (a stable, damped second-order mode)");
  }

  const ForceDisturbanceParams& d = p.force_disturbance;
  require_non_negative(d.rms_V, where, "disturbance.force.rms_V");
  require_positive(d.bandwidth_Hz, where, "disturbance.force.bandwidth_Hz");

  const RunoutParams& r = p.runout;
  require_positive(r.spindle_rpm, where, "disturbance.runout.spindle_rpm");
  require(r.harmonics.size() == r.amplitudes_um.size() && r.harmonics.size() == r.phases_deg.size(), where,
          "disturbance.runout: harmonics, amplitudes_um and phases_deg must have the same length");
  for (std::size_t i = 0; i < r.harmonics.size(); ++i) {
    require(r.harmonics[i] >= 1, where,
            "parameter 'disturbance.runout.harmonics[" + std::to_string(i) + "]' must be >= 1");
    require_non_negative(r.amplitudes_um[i], where, "disturbance.runout.amplitudes_um[" + std::to_string(i) + "]");
    require_finite(r.phases_deg[i], where, "disturbance.runout.phases_deg[" + std::to_string(i) + "]");
  }

  const SensorParams& s = p.sensor;
  require_positive(s.ldv_um_per_V, where, "sensor.ldv_um_per_V");
  require_positive(s.adc_full_scale_V, where, "sensor.adc_full_scale_V");
  require(s.adc_bits >= 2 && s.adc_bits <= 16, where,
          "parameter 'sensor.adc_bits' = " + std::to_string(s.adc_bits) + " must be within [2, 16] (int16 counts)");
  require_non_negative(s.noise_rms_um, where, "sensor.noise_rms_um");

  require(p.dac.bits >= 2 && p.dac.bits <= 16, where,
          "parameter 'dac.bits' = " + std::to_string(p.dac.bits) + " must be within [2, 16]");
  require_positive(p.dac.full_scale_V, where, "dac.full_scale_V");

  require_positive(p.numerics.max_substep_s, where, "numerics.max_substep_s");
}

namespace {
// `source` is the file name, or "preset 'hdd'"; `where` names it in messages.
PlantParams parse_plant(std::string_view text, const std::string& source, const std::string& where) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& error) {
    std::ostringstream out;
    out << "line " << error.source().begin.line << ", column " << error.source().begin.column << ": "
        << error.description();
    fail(where, out.str());
  }

  PlantParams p;
  p.source = source;
  {
    std::set<std::string> known = {"name",        "rigid_body", "friction", "modes",
                                   "disturbance", "sensor",     "dac",      "numerics"};
    for (const auto& [key, value] : root) {
      if (!known.contains(std::string(key.str())))
        fail(where, "line " + std::to_string(value.source().begin.line) + ": unknown parameter '" +
                        std::string(key.str()) + "'");
    }
    const toml::node* name = root.get("name");
    if (name == nullptr) fail(where, "missing parameter 'name'");
    if (!name->is_string()) fail(where, "parameter 'name' must be a string");
    p.name = name->as_string()->get();
  }
  {
    TableReader t(root, "rigid_body", where);
    const bool has_m = t.has("m");
    const bool has_inverse = t.has("inverse_m");
    if (has_m == has_inverse) fail(where, "exactly one of 'rigid_body.m' or 'rigid_body.inverse_m' must be given");
    if (has_m) {
      const double m = t.number("m");
      if (!(m > 0.0)) fail(where, "parameter 'rigid_body.m' = " + describe(m) + " must be > 0");
      p.rigid.inverse_mass_um_per_V_s2 = 1.0 / m;
    } else {
      const double inverse_m = t.number("inverse_m");
      if (!(inverse_m > 0.0)) fail(where, "parameter 'rigid_body.inverse_m' = " + describe(inverse_m) + " must be > 0");
      p.rigid.inverse_mass_um_per_V_s2 = inverse_m;
    }
    p.rigid.initial_position_um = t.number("initial_position_um");
    p.rigid.initial_velocity_um_s = t.number("initial_velocity_um_s");
    t.reject_unknown();
  }
  {
    TableReader t(root, "friction", where);
    p.friction.enabled = t.boolean("enabled");
    p.friction.sigma0_V_per_um = t.number("sigma0");
    p.friction.sigma1_V_s_per_um = t.number("sigma1");
    p.friction.sigma2_V_s_per_um = t.number("sigma2");
    p.friction.fc_V = t.number("fc");
    p.friction.fs_V = t.number("fs");
    p.friction.dxs_um_s = t.number("dxs");
    p.friction.initial_z_um = t.number("initial_z");
    if (t.has("change_at_s")) p.friction.change_at_s = t.number("change_at_s");
    if (t.has("change_factor")) p.friction.change_factor = t.number("change_factor");
    const std::string alpha = t.string("alpha");
    if (alpha != "eq4")
      fail(where, "parameter 'friction.alpha' = \"" + alpha +
                      "\": only \"eq4\" is available in a file "
                      "(a general alpha(x, dx) is set in code through FrictionParams::alpha_override)");
    t.reject_unknown();
  }
  {
    TableReader t(root, "modes", where);
    p.modes.enabled = t.boolean("enabled");
    const toml::array& list = t.array("mode");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const toml::table* entry = list.get(i)->as_table();
      const std::string name = "modes.mode[" + std::to_string(i) + "]";
      if (entry == nullptr) fail(where, "'" + name + "' must be a table ([[modes.mode]])");
      TableReader m(*entry, name, where, true);
      ModeParams mode;
      mode.name = m.string("name");
      const std::vector<double> num = m.numbers("numerator");
      const std::vector<double> den = m.numbers("denominator");
      if (num.size() != 3) fail(where, "parameter '" + name + ".numerator' must have 3 coefficients [s^2, s, 1]");
      if (den.size() != 3) fail(where, "parameter '" + name + ".denominator' must have 3 coefficients [s^2, s, 1]");
      std::copy(num.begin(), num.end(), mode.numerator.begin());
      std::copy(den.begin(), den.end(), mode.denominator.begin());
      m.reject_unknown();
      p.modes.modes.push_back(mode);
    }
    t.reject_unknown();
  }
  {
    TableReader disturbance(root, "disturbance", where);
    const toml::node& force_node = disturbance.node("force");
    const toml::node& runout_node = disturbance.node("runout");
    if (!force_node.is_table()) fail(where, "'disturbance.force' must be a table");
    if (!runout_node.is_table()) fail(where, "'disturbance.runout' must be a table");
    disturbance.reject_unknown();

    TableReader force(*force_node.as_table(), "disturbance.force", where, true);
    p.force_disturbance.enabled = force.boolean("enabled");
    p.force_disturbance.rms_V = force.number("rms_V");
    p.force_disturbance.bandwidth_Hz = force.number("bandwidth_Hz");
    const std::int64_t force_seed = force.integer("seed");
    if (force_seed < 0) fail(where, "parameter 'disturbance.force.seed' must be >= 0");
    p.force_disturbance.seed = static_cast<std::uint64_t>(force_seed);
    force.reject_unknown();

    TableReader runout(*runout_node.as_table(), "disturbance.runout", where, true);
    p.runout.enabled = runout.boolean("enabled");
    p.runout.spindle_rpm = runout.number("spindle_rpm");
    for (double h : runout.numbers("harmonics")) {
      if (h != std::floor(h) || h < 1.0 || h > 1000.0)
        fail(where, "parameter 'disturbance.runout.harmonics' entries must be whole numbers >= 1, got " + describe(h));
      p.runout.harmonics.push_back(static_cast<int>(h));
    }
    p.runout.amplitudes_um = runout.numbers("amplitudes_um");
    p.runout.phases_deg = runout.numbers("phases_deg");
    runout.reject_unknown();
  }
  {
    TableReader t(root, "sensor", where);
    p.sensor.ldv_um_per_V = t.number("ldv_um_per_V");
    p.sensor.adc_full_scale_V = t.number("adc_full_scale_V");
    p.sensor.adc_bits = static_cast<int>(t.integer("adc_bits"));
    p.sensor.quantize = t.boolean("quantize");
    p.sensor.noise_enabled = t.boolean("noise_enabled");
    p.sensor.noise_rms_um = t.number("noise_rms_um");
    const std::int64_t seed = t.integer("noise_seed");
    if (seed < 0) fail(where, "parameter 'sensor.noise_seed' must be >= 0");
    p.sensor.noise_seed = static_cast<std::uint64_t>(seed);
    t.reject_unknown();
  }
  {
    TableReader t(root, "dac", where);
    p.dac.bits = static_cast<int>(t.integer("bits"));
    p.dac.full_scale_V = t.number("full_scale_V");
    p.dac.quantize = t.boolean("quantize");
    t.reject_unknown();
  }
  {
    TableReader t(root, "numerics", where);
    p.numerics.max_substep_s = t.number("max_substep_s");
    t.reject_unknown();
  }
  validate(p, where);
  return p;
}

}  // namespace

PlantParams load_plant_file(const std::filesystem::path& file) {
  const std::string where = "plant file '" + file.string() + "'";
  if (!std::filesystem::exists(file)) fail(where, "does not exist");
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(where, "cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_plant(text.str(), file.string(), where);
}

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const auto& preset : detail::kPresets) names.emplace_back(preset.name);
  return names;
}

PlantParams load_preset(const std::string& name) {
  for (const auto& preset : detail::kPresets)
    if (preset.name == name) return parse_plant(preset.text, "preset '" + name + "'", "plant preset '" + name + "'");
  std::string known;
  for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::runtime_error("unknown plant preset '" + name + "' (presets: " + known + ")");
}

bool names_a_file(const std::string& plant) {
  return plant.find('/') != std::string::npos || (plant.size() > 5 && plant.ends_with(".toml"));
}

PlantParams load_plant(const std::string& preset_or_file) {
  if (preset_or_file.empty()) throw std::runtime_error("--plant: empty (a preset name or a plant file)");
  if (names_a_file(preset_or_file)) return load_plant_file(preset_or_file);
  for (const auto& preset : detail::kPresets)
    if (preset.name == preset_or_file) return load_preset(preset_or_file);
  std::string known;
  for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::runtime_error("plant '" + preset_or_file + "' is neither a preset (" + known +
                           ") nor a plant file (a path with '/' or a name ending in .toml)");
}

}  // namespace hddservo::sim
