// The Q format of every signal of the 10 kHz loop, in one place. docs/scaling.md gives the
// unit, range, resolution and the reason for each; tests/unit/test_scaling.cpp checks the
// ranges against the paper's scenarios.
#pragma once

#include <cstdint>

#include "fixed/q.hpp"

namespace hddservo::control {

using fixed::Q32;
using fixed::Q64;

inline constexpr std::int32_t kSampleRate_Hz = 10000;  // the discretization assumes T = 0.1 ms
inline constexpr int kMaxNodesPerAxis = 7;              // RBF grid: up to 7 x 7 = 49 nodes
inline constexpr int kMaxNodes = kMaxNodesPerAxis * kMaxNodesPerAxis;

using Position_um = Q32<24>;         // x, x_d, e: +-128 um, LSB 6.0e-8 um
using Velocity_um_s = Q32<14>;       // dx, dx_d, de, r: +-131072 um/s, LSB 6.1e-5 um/s
using Accel_um_s2 = Q32<2>;          // ddx_d, ddx_r: +-5.4e8 um/s^2, LSB 0.25 um/s^2
using Volts = Q32<27>;               // u and every term of it: +-16 V, LSB 7.5e-9 V
using Unit = Q32<30>;                // S_i, sat(r / Phi), sin, cos: [-2, 2), LSB 9.3e-10
using Rate_per_s = Q32<16>;          // lambda: +-32768 1/s
using Frequency_Hz = Q32<16>;        // reference and filter frequencies

// Adaptive estimates: 64-bit states, so that T * gain * regressor (1e-10 of the value per
// sample and less) and the sigma-modification leakage never round away.
using SigmaHat = Q64<70>;            // V s/um: +-7.8e-3, LSB 8.5e-22
using MassHat = Q64<83>;             // V s^2/um: +-9.5e-7 (39x the drive's 2.44e-8), LSB 1.0e-25
using VoltsWide = Q64<59>;           // phi_hat, PID integrator, W_hat_i as read out: +-16 V, LSB 1.7e-18 V

}  // namespace hddservo::control
