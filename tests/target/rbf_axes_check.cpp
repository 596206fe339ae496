// The per-axis Gaussians in assembly (control/rbf_axes_armv7m.S / _armv6m.S) against their C++
// reference (evaluate_rbf_axes_reference) and against the Gaussian as first written (flush at
// |d'| >= 8, then the exp2 with its own flush), on the emulated core. Inputs: every shift 1..60 on
// both axes, mantissas in [2^30, 2^31) and 0, coordinates anywhere in int32 (and its extremes),
// offsets placed so that d' lands near 0, at the flush threshold kFlushQ24, at 2^27 (|d'| = 8),
// at 2^31 (the s < 32 path's 32-bit limit) or anywhere (|K| < 2^62, the commit-time bound);
// grids of 1..7 centres per axis. The outputs past n must stay untouched. Exit status 0 if all agree.
#include <cstdint>

#include "control/rbf_network.hpp"
#include "cortex_m/console.hpp"
#include "xorshift64.hpp"

namespace {
using namespace hddservo;
using control::detail::kFlushQ24;

using target_test::below;
using target_test::next;

std::int64_t pick_d() {
  const std::int64_t sign = below(2) == 0 ? -1 : 1;
  switch (below(6)) {
    case 0:
      return sign * below(1u << 24);  // |d'| < 1
    case 1:
      return sign * (std::int64_t{kFlushQ24} - 2 + below(4));
    case 2:
      return sign * ((std::int64_t{1} << 27) - 2 + below(4));
    case 3:
      return sign * ((std::int64_t{1} << 31) - 2 + below(4));
    case 4:
      return sign * below(kFlushQ24);
    default:
      return static_cast<std::int64_t>(next()) >> below(64);
  }
}

std::int32_t coordinate() {
  switch (below(8)) {
    case 0:
      return INT32_MAX;
    case 1:
      return INT32_MIN;
    default:
      return static_cast<std::int32_t>(next() >> 32);
  }
}

// K = d 2^s - value m + r, r in [0, 2^s): d' = d exactly, if that K is below 2^62; else any K.
std::int64_t offset_for(std::int32_t value, std::int32_t m, std::int32_t s) {
  constexpr std::int64_t kLimit = std::int64_t{1} << 62;
  const std::int64_t d = pick_d();
  const std::int64_t r = static_cast<std::int64_t>(next() & ((std::uint64_t{1} << s) - 1));
  const std::int64_t p = std::int64_t{value} * m;
  std::int64_t k = 0;
  if (d < (kLimit >> s) && d > -(kLimit >> s) && !__builtin_sub_overflow(d * (std::int64_t{1} << s), p, &k) &&
      !__builtin_add_overflow(k, r, &k) && k < kLimit && k > -kLimit)
    return k;
  return static_cast<std::int64_t>(next()) >> 2;
}

// The Gaussian as first written (control/rbf_network.hpp before the assembly), in int64.
std::int32_t gaussian_as_written(std::int32_t value, const control::RbfAxis& axis, std::size_t i) {
  const std::int64_t t = std::int64_t{value} * axis.mantissa + axis.offset[i];
  const std::int64_t d = t >> axis.shift;
  if (d >= (1 << 27) || d <= -(1 << 27)) return 0;
  const auto a = static_cast<std::uint64_t>(d < 0 ? -d : d);
  return fixed::exp2_neg_q24(static_cast<std::int32_t>((a * a + (1u << 23)) >> 24));
}

control::RbfConfig config;
control::RbfAxisOutputs gx_asm, gv_asm, gx_ref, gv_ref;
}  // namespace

int main() {
  auto& out = cortex_m::console();
  constexpr int kCases = 6000;
  constexpr std::int32_t kUntouched = 0x5A5A5A5A;
  int mismatches = 0, evaluated = 0, flushed = 0, low_path = 0;
  std::uint64_t checksum = 0;
  for (int n = 0; n < kCases; ++n) {
    control::RbfConfig& c = config;
    c.nx = static_cast<std::int32_t>(1 + below(control::kMaxNodesPerAxis));
    c.nv = static_cast<std::int32_t>(1 + below(control::kMaxNodesPerAxis));
    const std::int32_t x = coordinate(), v = coordinate();
    c.axis_x.shift = 1 + n % 60;
    c.axis_v.shift = 1 + (n / 60 + n) % 60;
    for (control::RbfAxis* axis : {&c.axis_x, &c.axis_v}) {
      axis->mantissa = below(8) == 0 ? 0 : static_cast<std::int32_t>((1u << 30) + below(1u << 30));
      const std::int32_t value = axis == &c.axis_x ? x : v;
      for (auto& k : axis->offset) k = offset_for(value, axis->mantissa, axis->shift);
    }
    gx_asm.fill(control::Unit::from_raw(kUntouched));
    gv_asm.fill(control::Unit::from_raw(kUntouched));
    gx_ref = gx_asm;
    gv_ref = gv_asm;
    control::hddservo_rbf_axes(&c, x, v, gx_asm.data(), gv_asm.data(), fixed::kExp2NegTableQ30.data());
    control::evaluate_rbf_axes_reference(c, control::Position_um::from_raw(x), control::Velocity_um_s::from_raw(v),
                                         gx_ref, gv_ref);
    bool same = true;
    for (std::size_t i = 0; i < control::kMaxNodesPerAxis; ++i) {
      same = same && gx_asm[i].raw == gx_ref[i].raw && gv_asm[i].raw == gv_ref[i].raw;
      const bool in_x = static_cast<std::int32_t>(i) < c.nx, in_v = static_cast<std::int32_t>(i) < c.nv;
      same = same && (in_x ? gx_ref[i].raw == gaussian_as_written(x, c.axis_x, i) : gx_ref[i].raw == kUntouched);
      same = same && (in_v ? gv_ref[i].raw == gaussian_as_written(v, c.axis_v, i) : gv_ref[i].raw == kUntouched);
      for (const std::int32_t g : {in_x ? gx_ref[i].raw : -1, in_v ? gv_ref[i].raw : -1}) {
        if (g < 0) continue;
        ++(g == 0 ? flushed : evaluated);
        checksum = checksum * 31u + static_cast<std::uint32_t>(g);
      }
    }
    low_path += (c.axis_x.shift < 32 ? c.nx : 0) + (c.axis_v.shift < 32 ? c.nv : 0);
    if (!same) {
      if (mismatches < 5) {
        out.str("MISMATCH case ")
            .dec(n)
            .str(" x=")
            .dec(x)
            .str(" v=")
            .dec(v)
            .str(" sx=")
            .dec(c.axis_x.shift)
            .str(" sv=")
            .dec(c.axis_v.shift)
            .nl();
      }
      ++mismatches;
    }
  }
  out.str("rbf_axes cases=")
      .dec(kCases)
      .str(" evaluated=")
      .dec(evaluated)
      .str(" flushed=")
      .dec(flushed)
      .str(" s_below_32=")
      .dec(low_path)
      .str(" checksum=")
      .hex64(checksum)
      .str(" mismatches=")
      .dec(mismatches)
      .nl();
  // Both outcomes and both shift paths must have been exercised for the comparison to mean anything.
  return mismatches == 0 && evaluated > kCases && flushed > kCases && low_path > kCases ? 0 : 1;
}
