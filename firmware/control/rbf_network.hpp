// Gaussian RBF network on a grid over (x, dx), eq. (11):
//
//   s_ij(x, dx) = exp(-((x - cx_i) / bx)^2) * exp(-((dx - cv_j) / bv)^2)
//
// A grid of centres makes the Gaussians separable: nx + nv exponentials per sample instead of
// nx * nv. The node outputs s_ij = gx_i gv_j are never formed in the step: the adaptive law uses
// them only as W^ . S = sum_i gx_i (sum_j W^_ij gv_j) and in the increment (T gamma |r| gx_i) gv_j
// (adaptive_nn.hpp). Node index n = i * nv + j.
//
// Per axis and sample: exp(-d^2) = 2^-(d sqrt(log2 e))^2, and sqrt(log2 e) / b is folded into the
// commit-time coefficient, so d' = (x - c_i) sqrt(log2 e) / b is one 32x32 product (x m, shared by
// all centres of the axis) plus a per-centre 64-bit offset K_i = 2^(s-1) - c_i m:
//   d'_i = floor((x m + K_i) / 2^s)  = round((x - c_i) m / 2^s)        (Q24)
//   y_i  = round(d'_i^2 / 2^24)       = d'_i^2 in Q24, then 2^-y_i from the exp2 table (Q30).
// |d'| >= kFlushQ24 (5.568: y >= 31, 2^-y below half an LSB of Q30) flushes to 0 before squaring
// (the same outputs as flushing at 8 and letting the exp2 flush), so y < 31 * 2^24.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "control/signals.hpp"
#include "fixed/exp.hpp"
#include "fixed/mul.hpp"
#include "fixed/typed.hpp"

namespace hddservo::control {

// One axis of the grid, as the step uses it (formed by derive_loop_config).
struct RbfAxis {
  std::int32_t mantissa = 0;  // sqrt(log2 e) / b = mantissa * 2^-shift, from the axis' Q format to Q24
  std::int32_t shift = 1;     // in [1, 60]
  std::array<std::int64_t, kMaxNodesPerAxis> offset{};  // 2^(shift-1) - c_i mantissa, |.| < 2^62
};

struct RbfConfig {
  std::int32_t nx = 1;
  std::int32_t nv = 1;
  std::array<Position_um, kMaxNodesPerAxis> centre_x{};
  std::array<Velocity_um_s, kMaxNodesPerAxis> centre_v{};
  RbfAxis axis_x;  // (x - c) in Q24 um   -> d' in Q24
  RbfAxis axis_v;  // (dx - c) in Q14 um/s -> d' in Q24

  std::int32_t node_count() const { return nx * nv; }
};

using RbfOutputs = std::array<Unit, kMaxNodes>;
using RbfAxisOutputs = std::array<Unit, kMaxNodesPerAxis>;

namespace detail {
// |d'| >= kFlushQ24 (5.568 in Q24) is exactly where y = round(d'^2 / 2^24) reaches 31 in Q24, i.e.
// where exp2_neg_q24 returns 0 (2^-31 rounds to 0 in Q30): the smallest a with
// a^2 + 2^23 >= 31 * 2^48. Flushing there gives the outputs of flushing at |d'| >= 8 and letting the
// exp2 flush; below it y < 31 * 2^24 fits 32 bits and needs no further test.
inline constexpr std::uint32_t kFlushQ24 = 93411586;
static_assert(std::uint64_t{kFlushQ24} * kFlushQ24 + (1u << 23) >= (std::uint64_t{31} << 48) &&
              std::uint64_t{kFlushQ24 - 1} * (kFlushQ24 - 1) + (1u << 23) < (std::uint64_t{31} << 48));

// 2^-(a^2 / 2^48) in Q30 for a = |d'| in Q24.
HDDSERVO_INLINE std::int32_t gaussian_of_distance(std::uint32_t a) {
  if (a >= kFlushQ24) return 0;
  const auto y = static_cast<std::int32_t>((fixed::umul(a, a) + (std::uint64_t{1} << 23)) >> 24);  // < 31 * 2^24
  return fixed::exp2_neg_q24_below31(y);
}

HDDSERVO_INLINE std::uint32_t magnitude(std::int32_t d) {
  const auto u = static_cast<std::uint32_t>(d);
  return d < 0 ? 0u - u : u;  // |INT32_MIN| = 2^31 (flushed)
}

// One axis: t_i = x m + K_i, d'_i = floor(t_i / 2^s), the branch on the commit-time shift taken
// once per axis. s >= 32: d' = int32(t_i >> 32) >> (s - 32), always an int32. s < 32: d' may need
// more than 32 bits (flushed then). Raw integers, as in the assembly it is the reference of: the
// run-time shift takes the axis' format into Q24 (RbfAxis, formed at commit).
HDDSERVO_INLINE void evaluate_axis(const RbfAxis& axis, std::int32_t n, std::int32_t value, RbfAxisOutputs& g) {
  const std::int64_t p = fixed::smul(value, axis.mantissa);  // |p| < 2^62
  const std::int32_t s = axis.shift;
  if (s >= 32) {
    for (std::int32_t i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const auto t_hi = static_cast<std::int32_t>((p + axis.offset[ui]) >> 32);
      g[ui] = Unit::from_raw(gaussian_of_distance(magnitude(t_hi >> (s - 32))));
    }
  } else {
    for (std::int32_t i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const std::int64_t d = fixed::shr_small(p + axis.offset[ui], s);
      const bool near = d > -std::int64_t{kFlushQ24} && d < std::int64_t{kFlushQ24};
      g[ui] = Unit::from_raw(near ? gaussian_of_distance(magnitude(static_cast<std::int32_t>(d))) : 0);
    }
  }
}
}  // namespace detail

// The Cortex-M cores run the same computation in assembly (rbf_axes_armv7m.S / _armv6m.S): GCC 12
// -Os spills the axis' product and shift in the loop (docs/targets.md has the counts).
// Arguments: the config, x, v, the outputs and the exp2 table (passed: no C++ symbol in the .S).
// tests/target/rbf_axes_check.cpp compares the two on the cores.
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_6M__)
#define HDDSERVO_RBF_AXES_ASM 1
extern "C" void hddservo_rbf_axes(const RbfConfig* c, std::int32_t x, std::int32_t v, Unit* gx, Unit* gv,
                                  const std::int32_t* exp2_table);
static_assert(offsetof(RbfConfig, nx) == 0 && offsetof(RbfConfig, nv) == 4 && offsetof(RbfConfig, axis_x) == 64 &&
                  offsetof(RbfConfig, axis_v) == 128 && offsetof(RbfAxis, mantissa) == 0 &&
                  offsetof(RbfAxis, shift) == 4 && offsetof(RbfAxis, offset) == 8 && sizeof(Unit) == 4,
              "the offsets the assembly uses");
#endif

// The C++ computation (the host, the twin and every other core run it; the reference of the assembly).
HDDSERVO_INLINE void evaluate_rbf_axes_reference(const RbfConfig& c, Position_um x, Velocity_um_s v, RbfAxisOutputs& gx,
                                                 RbfAxisOutputs& gv) {
  detail::evaluate_axis(c.axis_x, c.nx, x.raw, gx);
  detail::evaluate_axis(c.axis_v, c.nv, v.raw, gv);
}

// The per-axis Gaussians gx[0 .. nx), gv[0 .. nv). Cost: nx + nv exponentials.
HDDSERVO_INLINE void evaluate_rbf_axes(const RbfConfig& c, Position_um x, Velocity_um_s v, RbfAxisOutputs& gx,
                                       RbfAxisOutputs& gv) {
#if defined(HDDSERVO_RBF_AXES_ASM)
  hddservo_rbf_axes(&c, x.raw, v.raw, gx.data(), gv.data(), fixed::kExp2NegTableQ30.data());
#else
  evaluate_rbf_axes_reference(c, x, v, gx, gv);
#endif
}

// The node outputs s_ij = round(gx_i gv_j / 2^30) (telemetry, tests; not used by the step).
inline RbfOutputs node_outputs(const RbfConfig& c, const RbfAxisOutputs& gx, const RbfAxisOutputs& gv) {
  RbfOutputs s{};
  std::size_t n = 0;
  for (std::int32_t i = 0; i < c.nx; ++i)
    for (std::int32_t j = 0; j < c.nv; ++j)
      s[n++] = fixed::narrow_in_range<Unit>(
          fixed::round_to<Unit>(gx[static_cast<std::size_t>(i)] * gv[static_cast<std::size_t>(j)]));
  return s;
}

}  // namespace hddservo::control
