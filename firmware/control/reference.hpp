// Reference generators with exact derivatives: x_d, dx_d and ddx_d for the sample being computed.
//
//   sine:   x_d = offset + A sin(pi f t),  dx_d = A (pi f) cos(pi f t),  ddx_d = -A (pi f)^2 sin(pi f t)
//           (the paper writes A sin(pi f t): the tone is at f/2 Hz; we keep its notation)
//   square: x_d = offset + A for 0 <= t mod (2/f) < 1/f, offset otherwise; derivatives 0
//           (the jump itself is a step demand, as in the paper's Figs. 13-16)
//   const:  x_d = offset
//
// Phase is a 32-bit unsigned accumulator (one turn = 2^32), advanced once per sample.
#pragma once

#include <cstdint>

#include "control/signals.hpp"
#include "fixed/mul.hpp"
#include "fixed/trig.hpp"
#include "fixed/typed.hpp"

namespace hddservo::control {

enum class ReferenceType : std::uint8_t { constant = 0, sine = 1, square = 2 };

// Phase advance per sample for ref_freq f (Q16 Hz): (f/2) T 2^32 = f 2^31 / 10^4, rounded.
// The frequency resolution is therefore 10^4 / 2^31 = 4.7e-6 Hz; the twin uses the same phase.
constexpr std::uint32_t phase_step_from_freq(std::int32_t freq_q16) {
  return static_cast<std::uint32_t>(((static_cast<std::int64_t>(freq_q16) << 15) + kSampleRate_Hz / 2) /
                                    kSampleRate_Hz);
}

struct ReferenceConfig {
  ReferenceType type = ReferenceType::constant;
  Position_um amplitude{};
  Position_um offset{};
  std::uint32_t phase_step = 0;            // (f/2) T 2^32, rounded
  Velocity_um_s velocity_amplitude{};      // A pi f
  AccelAmplitude_um_s2 accel_amplitude{};  // A (pi f)^2
  Position_um square_high{};               // offset + A, saturated (formed at commit)
};

struct ReferenceSample {
  Position_um x_d{};
  Velocity_um_s dx_d{};
  Accel_um_s2 ddx_d{};
};

class ReferenceGenerator {
 public:
  void reset() { phase_ = 0; }
  std::uint32_t phase() const { return phase_; }

  // The reference at the current sample, then advance one period.
  HDDSERVO_INLINE ReferenceSample next(const ReferenceConfig& c) {
    ReferenceSample s{};
    next(c, s.x_d, s.dx_d, s.ddx_d);
    return s;
  }

  // The same, into the caller's variables (ServoLoop writes the controller input directly).
  HDDSERVO_INLINE void next(const ReferenceConfig& c, Position_um& x_d, Velocity_um_s& dx_d, Accel_um_s2& ddx_d) {
    const std::uint32_t phase = phase_;
    phase_ = phase + c.phase_step;
    dx_d = {};
    ddx_d = {};
    if (c.type == ReferenceType::sine) {
      // No saturation needed, by the ranges checked at commit: |offset| + A <= 100 um < 128 um;
      // |A pi f| <= INT32_MAX (Q14) and |A (pi f)^2| < 2^29 (Q0), times |sin|, |cos| <= 1.
      using fixed::narrow_in_range;
      using fixed::round_to;
      const fixed::SinCos sc = fixed::sincos_turns(phase);
      x_d = fixed::add_in_range(c.offset, narrow_in_range<Position_um>(round_to<Position_um>(c.amplitude * sc.sin)));
      dx_d = narrow_in_range<Velocity_um_s>(round_to<Velocity_um_s>(c.velocity_amplitude * sc.cos));
      ddx_d = narrow_in_range<Accel_um_s2>(-round_to<Accel_um_s2>(c.accel_amplitude * sc.sin));
    } else if (c.type == ReferenceType::square && phase < 0x80000000u) {
      x_d = c.square_high;
    } else {
      x_d = c.offset;  // constant, the low half of the square wave (and any other type: none)
    }
  }

 private:
  std::uint32_t phase_ = 0;
};

}  // namespace hddservo::control
