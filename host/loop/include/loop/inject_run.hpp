// The loop measurement in-process (hddsim closed-loop --inject, tests/host/test_loop_frf.cpp): the
// fixed-point ServoLoop with its injection point (app/injection.hpp) closed around the simulated
// drive, a stepped sine run frequency by frequency as servoctl frf runs it on a drive: a COMMIT
// with inject_kind = 1 and inject_freq = f, settling, a window of whole periods, analyse_sine().
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "app/servo_loop.hpp"
#include "loop/drive_side.hpp"
#include "loop/loop_frf.hpp"
#include "loop/margins.hpp"
#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {

struct InjectOptions {
  // d's amplitude: amplitude_V, times (f / knee)^2 above the knee, at most amplitude_max_V. Above
  // a few hundred Hz the plant (~1/(m w^2)) moves the head by a few ADC counts only; the shaped
  // amplitude keeps the position well above the ADC's resolution (0 knee: constant).
  double amplitude_V = 0.1;
  double knee_Hz = 670;
  double amplitude_max_V = 2.0;
  double settle_s = 0.05;  // after each commit, at least settle_cycles periods
  int settle_cycles = 5;
  double measure_s = 0.2;  // the analysed window, at least measure_cycles periods
  int measure_cycles = 8;
  int blocks = 4;          // coherence blocks
  double initial_s = 0.3;  // before the first point, without injection
  bool computational_delay = true;
  bool adaptation = true;  // false: the NN law's estimates frozen (at zero from the start: its linear part)
};

double injection_amplitude_V(const InjectOptions& o, double f_Hz);

// The firmware's frequency for a requested one: inject_freq in Q16 Hz, then its phase step.
double injection_frequency_Hz(double f_Hz);

class SimulatedFrf {
 public:
  // `set` is the controller's set; the reference is made constant (ref_type 0) and injection is
  // added per point. Throws std::runtime_error naming the parameter if the firmware refuses it.
  SimulatedFrf(const sim::PlantParams& plant, const params::ParamSet& set, const InjectOptions& options);
  ~SimulatedFrf();

  // One stepped-sine point at (the firmware's rounding of) f.
  FrfPoint measure(double f_Hz);
  // A chirp (inject_kind 3): f0 -> f1 linear in time over `period` samples, repeated; `settle`
  // whole periods dropped, `periods` analysed (analyse_periodic, every bin from f0 to f1).
  // The amplitude is options.amplitude_V (constant: a chirp is not shaped).
  std::vector<FrfPoint> measure_chirp(double f0_Hz, double f1_Hz, int period, int periods, int settle = 1);
  // The injection state after the last point (a stop is an error for the measurement).
  app::InjectionState last_state() const { return last_state_; }
  std::uint32_t samples_run() const { return drive_.index(); }

 private:
  void commit(const params::ParamSet& set);
  void run(std::uint32_t samples, std::vector<double>* d, std::vector<double>* u, std::vector<double>* e);

  std::unique_ptr<app::ServoLoop> loop_;
  DriveSide drive_;
  params::ParamSet set_;
  InjectOptions options_;
  app::InjectionState last_state_ = app::InjectionState::idle;
};

// The analytic discrete loop (margins.hpp) in FrfPoint form: L = C z^-1 P, S, T, and P z^-1 (the
// plant as the measurement sees it), coherence 1.
FrfPoint model_point(const LoopModel& m, double f_Hz);

}  // namespace hddservo::loop
