// The step's 32-bit helpers in their Cortex-M forms (fixed/q.hpp, fixed/mul.hpp: QADD/QSUB on
// ARMv7E-M, ADDS/SUBS + V-flag assembly on ARMv6-M, the ARMv6-M 16x32 product, the 32-bit DAC
// saturation, the velocity difference, sin and cos together) against plain 64-bit C references
// on the emulated core, over pseudo-random and extreme operands. The golden vectors rarely
// reach the saturating paths; this does. Exit status 0 and " mismatches=0" if all agree.
#include <cstdint>

#include "control/velocity_estimator.hpp"
#include "cortex_m/console.hpp"
#include "xorshift64.hpp"
#include "fixed/mul.hpp"
#include "fixed/trig.hpp"

namespace {
using namespace hddservo::fixed;

using target_test::below;
using target_test::next;
// int32 operands of every magnitude, the rails and their neighbours often.
std::int32_t operand() {
  const std::uint32_t pick = static_cast<std::uint32_t>(next() >> 59);
  const auto r = static_cast<std::int32_t>(next() >> 32);
  switch (pick) {
    case 0:
      return INT32_MAX - static_cast<std::int32_t>(pick & 3u);
    case 1:
      return INT32_MIN + static_cast<std::int32_t>((next() >> 62));
    case 2:
      return 0;
    default:
      return r >> (next() >> 59);
  }
}
std::int32_t clamp32_ref(std::int64_t v) {
  return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : static_cast<std::int32_t>(v));
}
std::int16_t clamp16_ref(std::int64_t v) {
  return static_cast<std::int16_t>(v > 32767 ? 32767 : (v < -32768 ? -32768 : v));
}
}  // namespace

int main() {
  auto& out = cortex_m::console();
  std::uint32_t mismatches = 0, checks = 0;
  auto expect = [&](bool ok, const char* what) {
    ++checks;
    if (!ok && mismatches++ < 10) out.str("mismatch: ").str(what).nl();
  };
  for (int n = 0; n < 20000; ++n) {
    const std::int32_t a = operand(), b = operand();
    expect(add_sat32(a, b) == clamp32_ref(std::int64_t{a} + b), "add_sat32");
    expect(sub_sat32(a, b) == clamp32_ref(std::int64_t{a} - b), "sub_sat32");
    const std::int64_t w = (static_cast<std::int64_t>(next()) >> (next() >> 58));
    expect(saturate_to_int32(w) == clamp32_ref(w), "saturate_to_int32");
    expect(saturate_to_int16(w) == clamp16_ref(w), "saturate_to_int16");
    expect(saturate32_to_int16(a) == clamp16_ref(a), "saturate32_to_int16");
    const std::int32_t code = static_cast<std::int32_t>(next() >> 48) - 32768;  // ADC code
    expect(smul_16x32(code, b) == std::int64_t{code} * b, "smul_16x32");
    ScaledGain g;
    if (make_scaled_gain((next() >> 33) | 1u, static_cast<int>(next() % 140) - 40, g)) {
      expect(apply32_sat16(g, a) == clamp16_ref(g.apply(a)), "apply32_sat16");
      expect(apply32(g, a) == g.apply(a), "apply32");
      expect(apply_to_product(g, smul_16x32(code, g.mantissa)) == g.apply(code), "apply_to_product");
    }
    const std::int32_t d = clamp32_ref(std::int64_t{a} - b);
    expect(hddservo::control::VelocityEstimator::difference_q14(a, b) == clamp32_ref((std::int64_t{d} * 625 + 32) >> 6),
           "difference_q14");
    const auto phase = static_cast<std::uint32_t>(next() >> 32);
    const SinCos sc = sincos_turns(phase);
    expect(sc.sin == sin_turns(phase) && sc.cos == cos_turns(phase), "sincos_turns");
  }
  out.str("step_arith_check checks=").udec(checks).str(" mismatches=").udec(mismatches).nl();
  return mismatches == 0 ? 0 : 1;
}
