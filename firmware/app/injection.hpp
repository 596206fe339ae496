// Loop measurement (docs/frf.md): a test signal d added to the controller's command, u = c + d,
// so that a host can measure the loop from the time series of d, u and e (servoctl frf, hddsim
// closed-loop --inject). The generators are fixed point, one call per sample, fixed cost:
//
//   sine:  d = A sin(2 pi f k T) from a 32-bit phase accumulator (one turn = 2^32), the same
//          quarter-wave table as the reference (fixed/trig.hpp); a stepped sine is a sequence of
//          commits of inject_freq (each COMMIT with injection on starts a new run at phase 0).
//   prbs:  d = +-A from a 15-bit maximal-length LFSR (x^15 + x^14 + 1, period 32767 samples),
//          the bit held for inject_prbs_hold samples (flat spectrum up to ~ 0.44 / (hold T)).
//   chirp: d = A sin(phase), the phase step growing linearly from f0 to f1 over
//          inject_chirp_period samples, then restarting at f0 and phase 0: a periodic excitation,
//          so that after settling every whole period of the response is the same and a DFT over
//          whole periods has no leakage (the host averages periods: servoctl frf --method chirp).
//
// A run lasts inject_duration (0: until the next commit without injection). It stops, with d = 0
// from that sample on, when a fault latches, when c + d would leave the DAC range, or on a stop
// request (ServoApp::safe_state()). The commit refuses injection with the controller off, with a
// fault latched (ServoLoop::stage()) and with an amplitude above half the DAC range.
#pragma once

#include <cstdint>

#include "control/signals.hpp"
#include "fixed/trig.hpp"
#include "fixed/typed.hpp"

namespace hddservo::app {

enum class InjectionKind : std::uint8_t { off = 0, sine = 1, prbs = 2, chirp = 3 };

// Why a run is not (or no longer) injecting; readable from the background (ServoLoop::injection_state()).
enum class InjectionState : std::uint8_t {
  idle = 0,                // no run since the last commit without injection
  running = 1,             // injecting
  done = 2,                // inject_duration elapsed
  stopped_fault = 3,       // a fault latched during the run
  stopped_saturation = 4,  // c + d would have left the DAC range: that sample and the rest without d
  stopped_request = 5,     // ServoLoop::stop_injection() (safe state)
};

struct InjectionConfig {
  control::Volts amplitude{};
  std::uint32_t phase_step = 0;  // f T 2^32, rounded
  std::uint32_t samples = 0;     // run length, 0: no end
  std::uint16_t prbs_hold = 1;   // samples per PRBS bit (>= 1)
  // chirp: the phase step at f0, its change per sample ((step(f1) - step(f0)) / period, rounded),
  // samples per period (>= 64)
  std::uint32_t chirp_step0 = 0;
  std::int32_t chirp_rate = 0;
  std::uint32_t chirp_period = 4096;
};

// Phase advance per sample for inject_freq f (Q16 Hz): f T 2^32 = f 2^32 / 10^4 (f < 5000 Hz: no wrap).
constexpr std::uint32_t injection_phase_step(std::int32_t freq_q16) {
  return static_cast<std::uint32_t>(((static_cast<std::int64_t>(freq_q16) << 16) + control::kSampleRate_Hz / 2) /
                                    control::kSampleRate_Hz);
}

class InjectionGenerator {
 public:
  // A new run: phase 0, the LFSR at its seed.
  void start() {
    phase_ = 0;
    count_ = 0;
    hold_ = 0;
    lfsr_ = kLfsrSeed;
    chirp_step_ = 0;
    chirp_left_ = 0;
  }
  std::uint32_t count() const { return count_; }  // samples of the run so far

  // d for this sample, then advance one sample.
  HDDSERVO_INLINE control::Volts next(InjectionKind kind, const InjectionConfig& c) {
    ++count_;
    if (kind == InjectionKind::sine) {
      const std::uint32_t phase = phase_;
      phase_ = phase + c.phase_step;
      // |A sin| <= A: in range.
      return fixed::narrow_in_range<control::Volts>(
          fixed::round_to<control::Volts>(c.amplitude * fixed::sin_turns(phase)));
    }
    if (kind == InjectionKind::chirp) {
      if (chirp_left_ == 0) {  // a period starts: f0, phase 0
        chirp_left_ = c.chirp_period;
        chirp_step_ = c.chirp_step0;
        phase_ = 0;
      }
      --chirp_left_;
      const std::uint32_t phase = phase_;
      phase_ = phase + chirp_step_;
      // Both ends below 5 kHz: the step stays in (0, 2^31) and the rounded rate keeps it there.
      chirp_step_ = static_cast<std::uint32_t>(static_cast<std::int32_t>(chirp_step_) + c.chirp_rate);
      return fixed::narrow_in_range<control::Volts>(
          fixed::round_to<control::Volts>(c.amplitude * fixed::sin_turns(phase)));
    }
    // prbs: the current bit, a new one every prbs_hold samples.
    const bool high = (lfsr_ & 1u) != 0;
    if (++hold_ >= c.prbs_hold) {
      hold_ = 0;
      const std::uint32_t state = lfsr_;
      const std::uint32_t bit = ((state >> 14) ^ (state >> 13)) & 1u;
      lfsr_ = static_cast<std::uint16_t>(((state << 1) | bit) & 0x7FFFu);
    }
    return high ? c.amplitude : control::Volts::from_raw(-c.amplitude.raw);
  }

  static constexpr std::uint16_t kLfsrSeed = 0x7FFFu;

 private:
  std::uint32_t phase_ = 0;
  std::uint32_t count_ = 0;
  std::uint16_t hold_ = 0;
  std::uint16_t lfsr_ = kLfsrSeed;
  std::uint32_t chirp_step_ = 0;
  std::uint32_t chirp_left_ = 0;  // samples left in the chirp's period
};

}  // namespace hddservo::app
