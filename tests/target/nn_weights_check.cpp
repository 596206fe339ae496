// The NN weight pass in assembly (control/nn_weights_armv7m.S / _armv6m.S) against its C++
// reference (nn_weights_reference), on the emulated core, over pseudo-random and extreme inputs:
// scaled weights anywhere in their range [-2^30, 2^30) (near the top, so the saturation fires, and
// near the bottom), increment mantissas up to 2^17 - 1 with every shift in [1, 31], both halving
// modes, grids 1x1 .. 7x7, Gaussians 0 .. 2^14 (Q14). Both must give the same weights and the same
// sum, bit for bit. Exit status 0 if they do.
#include <cstdint>

#include "control/nn_weights.hpp"
#include "cortex_m/console.hpp"
#include "xorshift64.hpp"

namespace {
using hddservo::control::kMaxNodes;
using hddservo::control::kMaxNodesPerAxis;
using hddservo::control::kWeightMax;
using hddservo::control::NnWeightFrame;
using hddservo::control::NnWeightRow;

using target_test::below;
using target_test::next;

std::int32_t weight() {
  switch (below(6)) {
    case 0:
      return kWeightMax - static_cast<std::int32_t>(below(1u << 20));  // saturates on most increments
    case 1:
      return -(1 << 30) + static_cast<std::int32_t>(below(1u << 20));
    case 2:
      return static_cast<std::int32_t>(below(1u << 8)) - 128;  // a few LSB
    case 3:
      return 0;
    default:
      return static_cast<std::int32_t>(below(1u << 31)) - (1 << 30);
  }
}
std::int32_t gaussian() {  // Q14 in [0, 1]
  switch (below(4)) {
    case 0:
      return 0;
    case 1:
      return 1 << 14;
    default:
      return static_cast<std::int32_t>(below((1u << 14) + 1u));
  }
}

std::int32_t v_asm[kMaxNodes], v_ref[kMaxNodes];
std::int32_t gv[kMaxNodesPerAxis];
NnWeightRow rows[kMaxNodesPerAxis];
}  // namespace

int main() {
  target_test::xorshift_state = 0x9E3779B97F4A7C15u;  // this image's seed
  auto& out = cortex_m::console();
  constexpr int kCases = 3000;
  int mismatches = 0, saturated = 0;
  std::uint64_t checksum = 0;
  for (int n = 0; n < kCases; ++n) {
    NnWeightFrame f;
    f.nx = static_cast<std::int32_t>(1 + below(kMaxNodesPerAxis));
    f.nv = static_cast<std::int32_t>(1 + below(kMaxNodesPerAxis));
    f.halve = static_cast<std::int32_t>(below(2));
    for (int i = 0; i < kMaxNodesPerAxis; ++i) {
      rows[i].gx = gaussian();
      rows[i].q = below(8) == 0 ? (1 << 17) - 1 : (below(8) == 0 ? 0 : static_cast<std::int32_t>(below(1u << 17)));
      rows[i].s = static_cast<std::int32_t>(1 + below(31));
      rows[i].half = 1u << (rows[i].s - 1);
      gv[i] = gaussian();
    }
    f.rows = rows;
    f.gv = gv;
    for (int i = 0; i < kMaxNodes; ++i) v_asm[i] = v_ref[i] = weight();
    const std::int64_t ws_asm = hddservo::control::hddservo_nn_weights(v_asm, &f);
    const std::int64_t ws_ref = hddservo::control::nn_weights_reference(v_ref, f);
    bool same = ws_asm == ws_ref;
    for (int i = 0; i < kMaxNodes; ++i) {
      same = same && v_asm[i] == v_ref[i];
      if (i < f.nx * f.nv && (v_ref[i] == kWeightMax || v_ref[i] == kWeightMax >> 1)) ++saturated;
      checksum = checksum * 31u + static_cast<std::uint32_t>(v_ref[i]);
    }
    checksum = checksum * 31u + static_cast<std::uint64_t>(ws_ref);
    if (!same) {
      if (mismatches < 5) {
        out.str("MISMATCH case ")
            .dec(n)
            .str(" nx=")
            .dec(f.nx)
            .str(" nv=")
            .dec(f.nv)
            .str(" halve=")
            .dec(f.halve)
            .str(" ws asm=")
            .hex64(static_cast<std::uint64_t>(ws_asm))
            .str(" ref=")
            .hex64(static_cast<std::uint64_t>(ws_ref))
            .nl();
      }
      ++mismatches;
    }
  }
  out.str("nn_weights cases=")
      .dec(kCases)
      .str(" saturated_weights=")
      .dec(saturated)
      .str(" checksum=")
      .hex64(checksum)
      .str(" mismatches=")
      .dec(mismatches)
      .nl();
  // The saturating path must have been exercised for the comparison to mean anything.
  return mismatches == 0 && saturated > 0 ? 0 : 1;
}
