// The weight pass of the adaptive NN law (adaptive_nn.hpp, eq. (18) and W^ . S) as a hand-written
// loop on the Cortex-M cores: GCC 12 (-Os and -O2) spills the 64-bit weight, the products and the
// shifts of the node body (52 instructions per node on the M4, 203 on the M0+, docs/targets.md).
//
// The assembly (nn_weights_armv7m.S, nn_weights_armv6m.S) computes exactly what the C++ reference
// nn_weights_reference() below computes (the host and every other core run that):
// per row i
//   q_i      = ((p32 gx_i + 2^29) >> 30) >> q_shift
// and per node j of the row
//   inner_i += int64(W_hi) * (gv_j >> 1)                        (the old W^, before the update)
//   leak     = (umulhi(W_lo, m) + 2^(ls-1) + int64(W_hi) m) >> ls   (round(W^ m 2^-(32+ls)))
//   W^       = add_sat_up(W^ - leak, (q_i gv_j + inc_half) >> s)
// then outer += (gx_i >> 1) * int32((inner_i + 2^31) >> 32), the return value.
// The golden-vector tests compare the host (C++) and QEMU (assembly) DAC sequences bit for bit;
// tests/target/nn_weights_check.cpp compares the two on the emulated core over random and extreme
// inputs (saturated weights, every shift).
#pragma once

#include <cstddef>
#include <cstdint>

#include "control/signals.hpp"
#include "fixed/mul.hpp"

namespace hddservo::control {

// Everything the pass needs for one sample, prepared by the caller (offsets are used by the .S).
struct NnWeightFrame {
  std::int32_t leak_m = 0;      //  0  weight_leak mantissa (>= 0, < 2^31)
  std::int32_t leak_s = 1;      //  4  weight_leak shift, in [1, 31]
  std::int32_t leak_ns = 31;    //  8  32 - leak_s
  std::uint32_t leak_half = 1;  // 12  2^(leak_s - 1)
  std::uint32_t inc_half = 1;   // 16  2^(s - 1)
  std::int32_t s = 1;           // 20  increment shift, in [1, 31]
  std::int32_t ns = 31;         // 24  32 - s
  std::int32_t nv = 1;          // 28  nodes per row, in [1, 7]
  std::int32_t nx = 1;          // 32  rows, in [1, 7]
  const std::int32_t* gv = nullptr;  // 36  the velocity-axis Gaussians (Q30, >= 0)
  const std::int32_t* gx = nullptr;  // 40  the position-axis Gaussians (Q30, >= 0)
  std::int32_t p32 = 0;         // 44  |r| mantissa(T gamma) >> k, in [0, 2^31)
  std::int32_t q_shift = 0;     // 48  in [0, 31]
};
static_assert(sizeof(void*) != 4 || (offsetof(NnWeightFrame, gv) == 36 && offsetof(NnWeightFrame, gx) == 40 &&
                                     offsetof(NnWeightFrame, q_shift) == 48 && sizeof(NnWeightFrame) == 52),
              "the offsets the assembly uses (32-bit cores)");

// The C++ reference: w, the nx * nv weights (Q59, row-major), updated in place. Returns W^ . S in
// Q53 (of the W^ before the update). Bounds (adaptive_nn.hpp): no saturation in the dot product,
// umulhi(W_lo, m) + 2^(ls-1) < 2^32, q gv + inc_half < 2^61; the weight add saturates one way.
inline std::int64_t nn_weights_reference(std::int64_t* w, const NnWeightFrame& f) {
  std::int64_t outer = 0;
  for (std::int32_t i = 0; i < f.nx; ++i) {
    const std::int32_t gx = f.gx[i];
    const auto q = static_cast<std::uint32_t>(fixed::mul_round<30>(f.p32, gx) >> f.q_shift);  // < 2^31
    std::int64_t inner = 0;
    for (std::int32_t j = 0; j < f.nv; ++j, ++w) {
      const std::int64_t wv = *w;
      const std::int32_t g = f.gv[j];
      inner = fixed::smlal(inner, static_cast<std::int32_t>(wv >> 32), g >> 1);
      const std::int64_t leaked = wv - fixed::round_mulhi_64x32(wv, f.leak_m, f.leak_s);  // |leak| <= |W|
      const std::uint64_t qg = fixed::umlal(f.inc_half, q, static_cast<std::uint32_t>(g));  // < 2^61
      *w = fixed::add_sat_up(leaked, fixed::shr_small(static_cast<std::int64_t>(qg), f.s));
    }
    outer = fixed::smlal(outer, gx >> 1, static_cast<std::int32_t>(fixed::round_shift<32>(inner)));
  }
  return outer;
}

#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_6M__)
#define HDDSERVO_NN_WEIGHTS_ASM 1
// The same function in assembly (nn_weights_armv7m.S / nn_weights_armv6m.S).
extern "C" std::int64_t hddservo_nn_weights(std::int64_t* w, const NnWeightFrame* f);
#endif

// What the step calls: the assembly on the Cortex-M cores, the reference everywhere else.
inline std::int64_t nn_weights(std::int64_t* w, const NnWeightFrame& f) {
#if defined(HDDSERVO_NN_WEIGHTS_ASM)
  return hddservo_nn_weights(w, &f);
#else
  return nn_weights_reference(w, f);
#endif
}

}  // namespace hddservo::control
