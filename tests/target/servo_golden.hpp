// Shared by the golden-vector image (servo_golden.cpp, on the emulated core) and its host twin
// (host/servo_golden_host.cpp, native build of the same firmware sources): how a run is set up.
// File formats: ADC input = int32 little-endian per sample; DAC output = int16 little-endian.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "app/servo_loop.hpp"
#include "params/param_table.hpp"
#include "params/scenarios.hpp"

namespace servo_golden {

// Stages the default parameter set with the scenario's reference and the controller
// (0 off, 1 PID, 2 adaptive NN, 3 PID + feedforward, 4 PID + DOB); the first step() takes it. False if the set is refused.
// inject_kind (0 off, 1 sine, 2 PRBS, 3 chirp; the table's defaults otherwise) measures the step
// with the loop measurement's generator on (servo_golden.elf ... inject_chirp): not a golden run.
inline bool configure(hddservo::app::ServoLoop& loop, int controller, std::string_view scenario, int inject_kind = 0) {
  const std::optional<hddservo::params::Scenario> s = hddservo::params::scenario_from_name(scenario);
  if (!s || controller < 0 || controller > 4) return false;
  auto set = hddservo::params::default_params();
  hddservo::params::apply_scenario(set, *s);
  set.set<hddservo::params::ParamId::controller>(controller);
  set.set<hddservo::params::ParamId::inject_kind>(inject_kind);
  return loop.stage(set).ok();
}

// FNV-1a over the DAC words as uint16: printed by both sides.
inline std::uint32_t fnv1a(std::uint32_t h, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  h = (h ^ (u & 0xFFu)) * 0x01000193u;
  h = (h ^ (u >> 8)) * 0x01000193u;
  return h;
}
inline constexpr std::uint32_t fnv1a_init = 0x811C9DC5u;

// One line describing sample k after step(): the loop's record and the adaptive estimates, all
// raw values in hex, so that the host and target dumps can be diffed to find where they part.
// Writes at most 400 characters plus a NUL into out; returns the length.
inline std::size_t dump_line(char* out, std::uint32_t k, const hddservo::app::ServoLoop& loop) {
  std::size_t n = 0;
  auto hex = [&](const char* name, std::uint64_t v, int digits) {
    while (*name != '\0') out[n++] = *name++;
    out[n++] = '=';
    for (int i = digits - 1; i >= 0; --i) {
      const auto d = static_cast<unsigned>((v >> (4 * i)) & 0xFu);
      out[n++] = static_cast<char>(d < 10 ? '0' + d : 'a' + (d - 10));
    }
    out[n++] = ' ';
  };
  const auto& r = loop.last();
  const auto& est = loop.nn().estimates();
  const auto& sig = loop.nn().signals();
  hex("k", k, 8);
  hex("adc", static_cast<std::uint32_t>(r.adc_counts), 8);
  hex("x", static_cast<std::uint32_t>(r.x.raw), 8);
  hex("v", static_cast<std::uint32_t>(r.v.raw), 8);
  hex("xd", static_cast<std::uint32_t>(r.ref.x_d.raw), 8);
  hex("dxd", static_cast<std::uint32_t>(r.ref.dx_d.raw), 8);
  hex("ddxd", static_cast<std::uint32_t>(r.ref.ddx_d.raw), 8);
  hex("e", static_cast<std::uint32_t>(r.e.raw), 8);
  hex("r", static_cast<std::uint32_t>(r.r.raw), 8);
  hex("ddxr", static_cast<std::uint32_t>(sig.ddx_r.raw), 8);
  hex("fric", static_cast<std::uint32_t>(sig.friction_term.raw), 8);
  hex("u", static_cast<std::uint32_t>(r.u.raw), 8);
  hex("dac", static_cast<std::uint16_t>(r.dac_counts), 4);
  hex("sigma", static_cast<std::uint64_t>(est.sigma_hat.raw), 16);
  hex("m", static_cast<std::uint64_t>(est.m_hat.raw), 16);
  hex("phi", static_cast<std::uint64_t>(est.phi_hat.raw), 16);
  std::uint64_t wsum = 0;  // all weights folded into one word
  for (const std::int32_t w : est.w_scaled) wsum = (wsum ^ static_cast<std::uint32_t>(w)) * 0x100000001B3ull;
  wsum = (wsum ^ est.w_scale) * 0x100000001B3ull;
  hex("w", wsum, 16);
  out[n - 1] = '\n';
  out[n] = '\0';
  return n;
}

}  // namespace servo_golden
