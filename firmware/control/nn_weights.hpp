// The weight pass of the adaptive NN law (adaptive_nn.hpp, eq. (18) and W^ . S), and the weights'
// representation, chosen for the smallest cores.
//
// Scaled weights. Every weight is one 32-bit integer V_ij times a scale shared by all weights:
//   W^_ij = c V_ij 2^-kWeightFrac  (volts),  c = w_scale 2^-32 in [1/2, 1),  V_ij in [0, 2^30)
// The leakage of (18), W^ <- (1 - a) W^ with a = T gamma sigma_w the same for every weight, is then
// one product per sample, c <- c (1 - a), instead of one per weight; when c drops below 1/2 it is
// doubled and every V_ij halved (floor: a weight that is only leaking decays to exactly 0, as the
// twin's does; n halvings at once when a > 1/2). The increment T gamma |r| S_ij is added to V_ij divided by c (times g = 1/c, kept
// beside c). A weight therefore costs, per node and sample, the dot-product term and the
// increment: two 32x16 products (three MULS on ARMv6-M), no 64-bit arithmetic. Resolution: 1 LSB
// of V is c 2^-28 V <= 3.7e-9 V (the DAC LSB is 1.5e-4 V); W^_ij saturates at c 2^2 >= 2 V (the
// increments are >= 0, so only upwards).
//
// Per sample the caller (adaptive_nn.hpp) prepares, per row i of the grid, gx_i and the increment
// mantissa q_i < 2^17 with its shift s_i in [1, 31] (T gamma |r| gx_i g 2^n, normalised), the
// velocity-axis Gaussians gv_j in Q14, and n in [0, 31] (the halvings). The pass computes
// per node, from the old V (before this sample's update):
//   inner_i += floor(V_ij gv_j / 2^16)                 (|.| < 2^28: 7 terms fit 32 bits)
//   V_ij     = min(V_ij + floor((q_i gv_j + 2^(s_i-1)) / 2^s_i), 2^30 - 1) >> n
// and per row outer += gx_i inner_i; it returns outer = sum_ij V_ij gx_i gv_j 2^-16 (the old V),
// to be multiplied by c. On the Cortex-M cores it is assembly (nn_weights_armv7m.S: SMLAWB, MLA,
// SSAT; nn_weights_armv6m.S), elsewhere nn_weights_reference() below; the golden-vector tests
// compare host and QEMU DAC sequences bit for bit, tests/target/nn_weights_check.cpp the two on
// the emulated core over random and extreme inputs.
#pragma once

#include <cstddef>
#include <cstdint>

#include "control/signals.hpp"
#include "fixed/mul.hpp"
#include "fixed/typed.hpp"

namespace hddservo::control {

inline constexpr int kWeightFrac = 28;                     // W^ = c V 2^-28 V
inline constexpr std::int32_t kWeightMax = (1 << 30) - 1;  // V saturates here (ARMv7-M: SSAT #31)
inline constexpr int kGaussianFrac = 14;                   // the Gaussians in the pass are Q14
inline constexpr std::int32_t kGaussianOne16 = 1 << kGaussianFrac;
inline constexpr int kDotTermShift = 16;  // dot_term: floor(V g / 2^16)

// The pass's quantities as types, for the C++ around it (adaptive_nn.hpp). The pass itself and
// its frame stay raw integers: the frame is the assembly's interface, and a scaled weight times
// its shared scale is not a Q format of its own.
using ScaledWeight = Q32<kWeightFrac, units::V>;  // V_ij, volts once times c
using Gaussian14 = Q32<kGaussianFrac>;            // gx_i, gv_j as the pass reads them
// What the pass returns: sum_ij V_ij gx_i gv_j 2^-16, volts once times c.
using WeightSum = fixed::Acc64<kWeightFrac + 2 * kGaussianFrac - kDotTermShift, units::V>;

// One row of the grid, prepared per sample (offsets are used by the .S).
// (No default member initialisers: the step's array of rows is filled, not first copied from a
// constant image.)
struct NnWeightRow {
  std::int32_t gx;     //  0  position-axis Gaussian, Q14 in [0, 2^14]
  std::int32_t q;      //  4  increment mantissa, in [0, 2^17)
  std::uint32_t half;  //  8  2^(s - 1)
  std::int32_t s;      // 12  increment shift, in [1, 31]
};
static_assert(sizeof(NnWeightRow) == 16, "the layout the assembly uses");

struct NnWeightFrame {
  const NnWeightRow* rows = nullptr;  //  0  nx rows
  const std::int32_t* gv = nullptr;   //  4  nv velocity-axis Gaussians, Q14 in [0, 2^14]
  std::int32_t nv = 1;                //  8  nodes per row, in [1, 7]
  std::int32_t nx = 1;                // 12  rows, in [1, 7]
  std::int32_t halve = 0;             // 16  n in [0, 31]: every weight is halved n times after its update
};
static_assert(sizeof(void*) != 4 || (offsetof(NnWeightFrame, gv) == 4 && offsetof(NnWeightFrame, nv) == 8 &&
                                     offsetof(NnWeightFrame, nx) == 12 && offsetof(NnWeightFrame, halve) == 16),
              "the offsets the assembly uses (32-bit cores)");

// floor(V g / 2^16) for V in [-2^30, 2^30), g in [0, 2^14]: the top 32 bits of the 48-bit product
// (ARMv7-M SMULWB/SMLAWB; ARMv6-M (V >> 16) g + ((V & 0xffff) g >> 16), the same value).
constexpr std::int32_t dot_term(std::int32_t v, std::int32_t g) {
  return static_cast<std::int32_t>(fixed::smul(v, g) >> kDotTermShift);
}

// The C++ reference: v, the nx * nv scaled weights (row-major, each in [-2^30, 2^30)), updated in
// place. Returns sum_i gx_i sum_j floor(V_ij gv_j / 2^16) of the V before the update.
// Bounds: |inner| < 7 2^28 < 2^31; |outer| < 7 2^14 2^31 < 2^48; q gv + half <= (2^17 - 1) 2^14 +
// 2^30 < 2^31 (unsigned: no overflow) and the increment < 2^30, so V + increment < 2^31.
inline std::int64_t nn_weights_reference(std::int32_t* v, const NnWeightFrame& f) {
  std::int64_t outer = 0;
  for (std::int32_t i = 0; i < f.nx; ++i) {
    const NnWeightRow& row = f.rows[i];
    std::int32_t inner = 0;
    for (std::int32_t j = 0; j < f.nv; ++j, ++v) {
      const std::int32_t w = *v;
      const std::int32_t g = f.gv[j];
      inner += dot_term(w, g);
      const auto increment = static_cast<std::int32_t>(
          (static_cast<std::uint32_t>(row.q) * static_cast<std::uint32_t>(g) + row.half) >> row.s);
      const std::int32_t updated = w + increment;
      *v = (updated > kWeightMax ? kWeightMax : updated) >> f.halve;
    }
    outer += fixed::smul(row.gx, inner);
  }
  return outer;
}

// The same sum without the update (adaptation frozen).
inline std::int64_t nn_dot_reference(const std::int32_t* v, const NnWeightFrame& f) {
  std::int64_t outer = 0;
  for (std::int32_t i = 0; i < f.nx; ++i) {
    std::int32_t inner = 0;
    for (std::int32_t j = 0; j < f.nv; ++j, ++v) inner += dot_term(*v, f.gv[j]);
    outer += fixed::smul(f.rows[i].gx, inner);
  }
  return outer;
}

#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_6M__)
#define HDDSERVO_NN_WEIGHTS_ASM 1
// The same function in assembly (nn_weights_armv7m.S needs the DSP instructions: ARMv7E-M).
extern "C" std::int64_t hddservo_nn_weights(std::int32_t* v, const NnWeightFrame* f);
#endif

// What the step calls: the assembly on the Cortex-M cores, the reference everywhere else.
inline std::int64_t nn_weights(std::int32_t* v, const NnWeightFrame& f) {
#if defined(HDDSERVO_NN_WEIGHTS_ASM)
  return hddservo_nn_weights(v, &f);
#else
  return nn_weights_reference(v, f);
#endif
}

}  // namespace hddservo::control
