#include "loop/trajectory.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "hostlib/csv.hpp"
#include "loop/drive_side.hpp"

namespace hddservo::loop {

FirmwareSample firmware_sample(const app::ServoLoop& loop, std::int32_t nodes) {
  FirmwareSample f;
  f.record = loop.last();
  const auto& e = loop.nn().estimates();
  f.sigma_hat = std::ldexp(static_cast<double>(e.sigma_hat.raw), -70);
  f.m_hat = std::ldexp(static_cast<double>(e.m_hat.raw), -83);
  f.phi_hat = std::ldexp(static_cast<double>(e.phi_hat.raw), -59);
  double w2 = 0;
  for (std::int32_t n = 0; n < nodes; ++n) {
    const double w = std::ldexp(static_cast<double>(e.w_hat(static_cast<std::size_t>(n)).raw), -59);
    w2 += w * w;
  }
  f.w_hat_norm = std::sqrt(w2);
  f.pid_integrator_V = std::ldexp(static_cast<double>(loop.pid().integrator().raw), -59);
  f.c_hat = std::ldexp(static_cast<double>(e.c_hat.raw), -59);
  f.theta_hat = std::ldexp(static_cast<double>(e.theta_hat.raw), -59);
  const auto& sig = loop.nn().signals();
  // The estimates after this sample's update; the compensation with the psi of this sample.
  f.friction_term_V = f.c_hat * std::ldexp(static_cast<double>(sig.psi.raw), -30) - f.theta_hat -
                      std::ldexp(static_cast<double>(sig.friction_term.raw), -27);
  return f;
}

std::string plant_csv(const std::vector<PlantSample>& rows) {
  std::string out = "k,adc_counts,dac_counts,y_um,x_um,v_um_s,z_um,friction_V,applied_V\n";
  for (const auto& r : rows)
    out += fmt::format("{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", r.k, r.adc_counts, r.dac_code,
                       r.y_um, r.x_um, r.v_um_s, r.z_um, r.friction_V, r.applied_V);
  return out;
}

std::string firmware_csv_header() {
  return "k,t_s,adc_counts,x_um,v_um_s,x_d_um,dx_d_um_s,e_um,r_um_s,u_V,dac_counts,mode,faults,generation,"
         "sigma_hat_V_s_per_um,m_hat_V_s2_per_um,phi_hat_V,w_hat_norm_V,pid_integrator_V,ddx_d_um_s2,c_hat_V,theta_hat_"
         "V,friction_term_V";
}

std::string firmware_csv_row(const FirmwareSample& f) {
  const auto& s = f.record;
  return fmt::format(
      "{},{:.4f},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g}"
      ",{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}",
      s.index, s.index * 1e-4, s.adc_counts, std::ldexp(s.x.raw, -24), std::ldexp(s.v.raw, -14),
      std::ldexp(s.ref.x_d.raw, -24), std::ldexp(s.ref.dx_d.raw, -14), std::ldexp(s.e.raw, -24),
      std::ldexp(s.r.raw, -14), std::ldexp(s.u.raw, -27), s.dac_counts, static_cast<int>(s.mode), s.faults,
      s.generation, f.sigma_hat, f.m_hat, f.phi_hat, f.w_hat_norm, f.pid_integrator_V, std::ldexp(s.ref.ddx_d.raw, -2),
      f.c_hat, f.theta_hat, f.friction_term_V);
}

std::uint64_t firmware_trace_hash(const std::vector<FirmwareSample>& rows) {
  // FNV-1a's step on 64-bit words, then a shift-xor so that high bits reach the low ones. Each
  // step is a bijection of h, so a run that differs from another in one word never hashes the same.
  std::uint64_t h = 0xcbf29ce484222325ull;
  const auto mix = [&h](std::uint64_t v) {
    h = (h ^ v) * 0x100000001b3ull;
    h ^= h >> 32;
  };
  const auto pair = [](std::int32_t hi, std::int32_t lo) {
    return (std::uint64_t{static_cast<std::uint32_t>(hi)} << 32) | static_cast<std::uint32_t>(lo);
  };
  const auto bits = [](double d) { return std::bit_cast<std::uint64_t>(d); };
  for (const auto& f : rows) {
    const auto& s = f.record;
    mix(pair(static_cast<std::int32_t>(s.index), static_cast<std::int32_t>(s.generation)));
    mix(pair(s.adc_counts, s.x.raw));
    mix(pair(s.v.raw, s.ref.x_d.raw));
    mix(pair(s.ref.dx_d.raw, s.ref.ddx_d.raw));
    mix(pair(s.e.raw, s.r.raw));
    mix(pair(s.u.raw, (std::int32_t{s.dac_counts} << 16) | (static_cast<std::int32_t>(s.mode) << 8) | s.faults));
    for (const double d :
         {f.sigma_hat, f.m_hat, f.phi_hat, f.w_hat_norm, f.pid_integrator_V, f.c_hat, f.theta_hat, f.friction_term_V})
      mix(bits(d));
  }
  return h;
}

std::string firmware_csv(const std::vector<FirmwareSample>& rows) {
  std::string out = firmware_csv_header() + "\n";
  for (const auto& f : rows) out += firmware_csv_row(f) + "\n";
  return out;
}

std::vector<FirmwareSample> read_firmware_csv(const std::string& path) {
  const hostlib::CsvTable t = hostlib::read_csv(path);
  const auto col = [&](const char* name) { return t.column(name); };
  const std::size_t k = col("k"), counts = col("adc_counts"), x = col("x_um"), v = col("v_um_s"), xd = col("x_d_um"),
                    dxd = col("dx_d_um_s"), e = col("e_um"), r = col("r_um_s"), u = col("u_V"), dac = col("dac_counts"),
                    mode = col("mode"), faults = col("faults"), gen = col("generation"),
                    sig = col("sigma_hat_V_s_per_um"), m = col("m_hat_V_s2_per_um"), phi = col("phi_hat_V"),
                    w = col("w_hat_norm_V"), pid = col("pid_integrator_V");
  // Optional (older records lack it): the reference's acceleration. (An index, not std::optional:
  // GCC 12 -O3 warns falsely about the latter.)
  const std::size_t none = t.columns.size();
  const std::size_t ddxd = t.has_column("ddx_d_um_s2") ? col("ddx_d_um_s2") : none;
  // Optional too: the friction learning's estimates and the law's friction compensation.
  const bool learned = t.has_column("c_hat_V") && t.has_column("theta_hat_V") && t.has_column("friction_term_V");
  const std::size_t c_hat = learned ? col("c_hat_V") : none, theta_hat = learned ? col("theta_hat_V") : none,
                    friction_term = learned ? col("friction_term_V") : none;
  std::vector<FirmwareSample> rows;
  rows.reserve(t.rows.size());
  const auto q = [](double value, int frac) {
    return static_cast<std::int32_t>(std::llround(std::ldexp(value, frac)));
  };
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& row = t.rows[i];
    if (row[mode] < 0 || row[mode] > 4)
      throw hostlib::CsvError(fmt::format("{}:{}: mode {} is not 0 .. 4", path, t.line_numbers[i], row[mode]));
    FirmwareSample f;
    auto& s = f.record;
    s.index = static_cast<std::uint32_t>(row[k]);
    s.adc_counts = static_cast<std::int32_t>(row[counts]);
    s.x = control::Position_um::from_raw(q(row[x], 24));
    s.v = control::Velocity_um_s::from_raw(q(row[v], 14));
    s.ref.x_d = control::Position_um::from_raw(q(row[xd], 24));
    s.ref.dx_d = control::Velocity_um_s::from_raw(q(row[dxd], 14));
    if (ddxd != none) s.ref.ddx_d = decltype(s.ref.ddx_d)::from_raw(q(row[ddxd], 2));
    s.e = control::Position_um::from_raw(q(row[e], 24));
    s.r = control::Velocity_um_s::from_raw(q(row[r], 14));
    s.u = control::Volts::from_raw(q(row[u], 27));
    s.dac_counts = static_cast<std::int16_t>(row[dac]);
    s.mode = static_cast<app::ControllerMode>(static_cast<int>(row[mode]));
    s.faults = static_cast<std::uint8_t>(row[faults]);
    s.generation = static_cast<std::uint32_t>(row[gen]);
    f.sigma_hat = row[sig];
    f.m_hat = row[m];
    f.phi_hat = row[phi];
    f.w_hat_norm = row[w];
    f.pid_integrator_V = row[pid];
    if (learned) {
      f.c_hat = row[c_hat];
      f.theta_hat = row[theta_hat];
      f.friction_term_V = row[friction_term];
    }
    rows.push_back(f);
  }
  return rows;
}

InProcessRun run_in_process(const sim::PlantParams& plant_params, const params::ParamSet& set, std::uint32_t samples,
                            bool computational_delay) {
  return run_in_process(plant_params, set, samples, computational_delay, Recording{});
}

InProcessRun run_in_process(const sim::PlantParams& plant_params, const params::ParamSet& set, std::uint32_t samples,
                            bool computational_delay, Recording recording) {
  auto loop = std::make_unique<app::ServoLoop>();
  if (const params::SetCheck check = loop->stage(set); !check.ok())
    throw std::runtime_error(
        fmt::format("parameter {}: {}", params::kParamTable[check.bad_index].name, params::to_string(check.status)));
  DriveSide drive(plant_params, computational_delay);
  const std::int32_t nodes = set.get<params::ParamId::rbf_nx>() * set.get<params::ParamId::rbf_nv>();
  InProcessRun run;
  if (recording.plant) run.plant.reserve(samples);
  if (recording.firmware) run.firmware.reserve(samples);
  for (std::uint32_t k = 0; k < samples; ++k) {
    PlantSample p;
    if (recording.plant) {
      p.k = k;
      p.adc_counts = drive.counts();
      p.y_um = drive.plant().position_um();
      p.x_um = drive.plant().rigid_position_um();
      p.v_um_s = drive.plant().velocity_um_s();
      p.z_um = drive.plant().bristle_z();
      p.friction_V = drive.plant().friction_V();
    }
    p.dac_code = loop->step(drive.counts());
    if (recording.firmware) run.firmware.push_back(firmware_sample(*loop, nodes));
    drive.apply(p.dac_code);
    if (recording.plant) {
      p.applied_V = drive.applied_V();
      run.plant.push_back(p);
    }
  }
  return run;
}

}  // namespace hddservo::loop
