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
inline constexpr int kMaxNodesPerAxis = 7;             // RBF grid: up to 7 x 7 = 49 nodes
inline constexpr int kMaxNodes = kMaxNodesPerAxis * kMaxNodesPerAxis;

// Units as exponents of um, s, V and turns (fixed::Dim): quantities of different units are
// different types even in the same format, and a product's unit is derived (fixed/typed.hpp).
namespace units {
using Um = fixed::Dim<1, 0, 0, 0>;
using Um_s = fixed::Dim<1, -1, 0, 0>;
using Um_s2 = fixed::Dim<1, -2, 0, 0>;
using V = fixed::Dim<0, 0, 1, 0>;
using One = fixed::Dimensionless;
using Per_s = fixed::Dim<0, -1, 0, 0>;  // a rate (lambda): 1/s
using Hz = fixed::Dim<0, -1, 0, 1>;     // a frequency: turns/s
using V_per_um = fixed::Dim<-1, 0, 1, 0>;
using V_s_per_um = fixed::Dim<-1, 1, 1, 0>;
using V_s2_per_um = fixed::Dim<-1, 2, 1, 0>;
}  // namespace units

using Position_um = Q32<24, units::Um>;      // x, x_d, e: +-128 um, LSB 6.0e-8 um
using Velocity_um_s = Q32<14, units::Um_s>;  // dx, dx_d, de, r: +-131072 um/s, LSB 6.1e-5 um/s
using Accel_um_s2 = Q32<2, units::Um_s2>;    // ddx_d, ddx_r: +-5.4e8 um/s^2, LSB 0.25 um/s^2
using Volts = Q32<27, units::V>;             // u and every term of it: +-16 V, LSB 7.5e-9 V
using Unit = Q32<30, units::One>;            // S_i, sat(r / Phi), sin, cos: [-2, 2), LSB 9.3e-10
using Rate_per_s = Q32<16, units::Per_s>;    // lambda: +-32768 1/s
using Frequency_Hz = Q32<16, units::Hz>;     // reference and filter frequencies: +-32768 Hz

// Gains, their unit in the name.
using Gain_V_per_um = Q32<28, units::V_per_um>;      // PID kp: +-8 V/um, LSB 3.7e-9 V/um
using Gain_V_s_per_um = Q32<38, units::V_s_per_um>;  // NN k, PID kd: +-7.8e-3 V s/um, LSB 3.6e-12
// The sine reference's A (pi f)^2: an integer, it reaches 1e9 um/s^2 (commit limits it to 2^29).
using AccelAmplitude_um_s2 = Q32<0, units::Um_s2>;

// Adaptive estimates: 64-bit states, so that T * gain * regressor (1e-10 of the value per
// sample and less) and the sigma-modification leakage never round away.
using SigmaHat = Q64<70, units::V_s_per_um>;  // V s/um: +-7.8e-3, LSB 8.5e-22
using MassHat = Q64<83, units::V_s2_per_um>;  // V s^2/um: +-9.5e-7 (39x the drive's 2.44e-8), LSB 1.0e-25
using VoltsWide = Q64<59, units::V>;          // phi_hat, PID integrator, W_hat_i as read out: +-16 V, LSB 1.7e-18 V

}  // namespace hddservo::control
