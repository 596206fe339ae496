// The NN weight pass in assembly (control/nn_weights_armv7m.S / _armv6m.S) against its C++
// reference (nn_weights_reference), on the emulated core, over pseudo-random and extreme inputs:
// weights anywhere in int64 (near INT64_MAX, so the saturating add fires, and near INT64_MIN),
// every leakage and increment shift in [1, 31], every q_shift, grids 1x1 .. 7x7, Gaussians 0 .. 1.
// Both must give the same weights and the same W^ . S, bit for bit. Exit status 0 if they do.
#include <cstdint>

#include "control/nn_weights.hpp"
#include "cortex_m/console.hpp"

namespace {
using hddservo::control::kMaxNodes;
using hddservo::control::kMaxNodesPerAxis;
using hddservo::control::NnWeightFrame;

std::uint64_t state = 0x9E3779B97F4A7C15u;
std::uint64_t next() {  // xorshift64*
  state ^= state >> 12;
  state ^= state << 25;
  state ^= state >> 27;
  return state * 0x2545F4914F6CDD1Du;
}
std::uint32_t below(std::uint32_t n) { return static_cast<std::uint32_t>(next() >> 32) % n; }

std::int64_t weight() {
  switch (below(6)) {
    case 0: return INT64_MAX - static_cast<std::int64_t>(next() >> 40);  // saturates on any increment
    case 1: return INT64_MIN + static_cast<std::int64_t>(next() >> 40);
    case 2: return static_cast<std::int64_t>(next() >> 32) - (std::int64_t{1} << 31);  // |W| < 1 LSB of Q27
    case 3: return 0;
    default: return static_cast<std::int64_t>(next());
  }
}
std::int32_t gaussian() {  // Q30 in [0, 1]
  switch (below(4)) {
    case 0: return 0;
    case 1: return 1 << 30;
    default: return static_cast<std::int32_t>(below((1u << 30) + 1u));
  }
}
std::int32_t shift() { return static_cast<std::int32_t>(1 + below(31)); }

std::int64_t w_asm[kMaxNodes], w_ref[kMaxNodes];
std::int32_t gx[kMaxNodesPerAxis], gv[kMaxNodesPerAxis];
}  // namespace

int main() {
  auto& out = cortex_m::console();
  constexpr int kCases = 3000;
  int mismatches = 0, saturated = 0;
  std::uint64_t checksum = 0;
  for (int n = 0; n < kCases; ++n) {
    NnWeightFrame f;
    f.nx = static_cast<std::int32_t>(1 + below(kMaxNodesPerAxis));
    f.nv = static_cast<std::int32_t>(1 + below(kMaxNodesPerAxis));
    f.leak_m = below(8) == 0 ? 0 : static_cast<std::int32_t>(below(1u << 31));
    f.leak_s = shift();
    f.leak_ns = 32 - f.leak_s;
    f.leak_half = 1u << (f.leak_s - 1);
    f.s = shift();
    f.ns = 32 - f.s;
    f.inc_half = 1u << (f.s - 1);
    f.p32 = below(8) == 0 ? INT32_MAX : static_cast<std::int32_t>(below(1u << 31));
    f.q_shift = below(2) == 0 ? 0 : static_cast<std::int32_t>(below(32));
    for (int i = 0; i < kMaxNodesPerAxis; ++i) {
      gx[i] = gaussian();
      gv[i] = gaussian();
    }
    f.gx = gx;
    f.gv = gv;
    for (int i = 0; i < kMaxNodes; ++i) w_asm[i] = w_ref[i] = weight();
    const std::int64_t ws_asm = hddservo::control::hddservo_nn_weights(w_asm, &f);
    const std::int64_t ws_ref = hddservo::control::nn_weights_reference(w_ref, f);
    bool same = ws_asm == ws_ref;
    for (int i = 0; i < kMaxNodes; ++i) {
      same = same && w_asm[i] == w_ref[i];
      if (w_ref[i] == INT64_MAX) ++saturated;
      checksum = checksum * 31u + static_cast<std::uint64_t>(w_ref[i]);
    }
    checksum = checksum * 31u + static_cast<std::uint64_t>(ws_ref);
    if (!same) {
      if (mismatches < 5) {
        out.str("MISMATCH case ").dec(n).str(" nx=").dec(f.nx).str(" nv=").dec(f.nv).str(" ls=").dec(f.leak_s)
            .str(" s=").dec(f.s).str(" q_shift=").dec(f.q_shift).str(" ws asm=").hex64(static_cast<std::uint64_t>(ws_asm))
            .str(" ref=").hex64(static_cast<std::uint64_t>(ws_ref)).nl();
      }
      ++mismatches;
    }
  }
  out.str("nn_weights cases=").dec(kCases).str(" saturated_weights=").dec(saturated).str(" checksum=")
      .hex64(checksum).str(" mismatches=").dec(mismatches).nl();
  // Both paths must have been exercised for the comparison to mean anything.
  return mismatches == 0 && saturated > 0 ? 0 : 1;
}
