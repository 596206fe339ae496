#include "loop/inject_run.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "app/injection.hpp"
#include "hostlib/param_units.hpp"

namespace hddservo::loop {
namespace {

using params::ParamId;

std::int32_t raw_of(std::size_t index, double value) {
  const hostlib::RawOrError r = hostlib::from_user(index, value);
  if (!r.raw) throw std::invalid_argument(r.error);
  return *r.raw;
}

}  // namespace

double injection_amplitude_V(const InjectOptions& o, double f_Hz) {
  const double shaped =
      o.knee_Hz > 0 && f_Hz > o.knee_Hz ? o.amplitude_V * (f_Hz / o.knee_Hz) * (f_Hz / o.knee_Hz) : o.amplitude_V;
  return std::min(shaped, std::max(o.amplitude_max_V, o.amplitude_V));
}

double injection_frequency_Hz(double f_Hz) {
  const std::int32_t raw = raw_of(params::kIndex<ParamId::inject_freq>, f_Hz);
  return app::injection_phase_step(raw) * 1e4 / 4294967296.0;
}

SimulatedFrf::SimulatedFrf(const sim::PlantParams& plant, const params::ParamSet& set, const InjectOptions& options)
    : loop_(std::make_unique<app::ServoLoop>()),
      drive_(plant, options.computational_delay),
      set_(set),
      options_(options) {
  set_.set<ParamId::ref_type>(0);
  set_.set<ParamId::inject_kind>(0);
  set_.set<ParamId::inject_duration>(0);
  loop_->set_adaptation_enabled(options.adaptation);
  commit(set_);
  run(static_cast<std::uint32_t>(std::llround(options.initial_s * 1e4)), nullptr, nullptr, nullptr);
}

SimulatedFrf::~SimulatedFrf() = default;

void SimulatedFrf::commit(const params::ParamSet& set) {
  if (const params::SetCheck check = loop_->stage(set); !check.ok())
    throw std::runtime_error(fmt::format("the firmware refused the set: parameter {}: {}",
                                         params::kParamTable[check.bad_index].name, params::to_string(check.status)));
}

void SimulatedFrf::run(std::uint32_t samples, std::vector<double>* d, std::vector<double>* u, std::vector<double>* e) {
  for (std::uint32_t k = 0; k < samples; ++k) {
    const std::int16_t code = loop_->step(drive_.counts());
    if (d) {
      const app::SampleRecord& r = loop_->last();
      d->push_back(std::ldexp(r.d.raw, -27));
      u->push_back(std::ldexp(r.u.raw, -27));
      e->push_back(std::ldexp(r.e.raw, -24));
    }
    drive_.apply(code);
  }
}

FrfPoint SimulatedFrf::measure(double f_Hz) {
  params::ParamSet set = set_;
  set.set<ParamId::inject_kind>(static_cast<std::int32_t>(app::InjectionKind::sine));
  set.set<ParamId::inject_freq>(raw_of(params::kIndex<ParamId::inject_freq>, f_Hz));
  set.set<ParamId::inject_amplitude>(
      raw_of(params::kIndex<ParamId::inject_amplitude>, injection_amplitude_V(options_, f_Hz)));
  const double f = injection_frequency_Hz(f_Hz);
  commit(set);
  run(static_cast<std::uint32_t>(window_samples(f, options_.settle_s, options_.settle_cycles)), nullptr, nullptr,
      nullptr);
  const int n = window_samples(f, options_.measure_s, options_.measure_cycles);
  std::vector<double> d, u, e;
  d.reserve(static_cast<std::size_t>(n));
  u.reserve(static_cast<std::size_t>(n));
  e.reserve(static_cast<std::size_t>(n));
  run(static_cast<std::uint32_t>(n), &d, &u, &e);
  last_state_ = loop_->injection_state();
  if (last_state_ != app::InjectionState::running)
    throw std::runtime_error(fmt::format("injection at {:.4g} Hz stopped (state {}): lower the amplitude", f,
                                         static_cast<int>(last_state_)));
  return analyse_sine(d, u, e, f, 1e-4, options_.blocks);
}

std::vector<FrfPoint> SimulatedFrf::measure_chirp(double f0_Hz, double f1_Hz, int period, int periods, int settle) {
  params::ParamSet set = set_;
  set.set<ParamId::inject_kind>(static_cast<std::int32_t>(app::InjectionKind::chirp));
  set.set<ParamId::inject_chirp_f0>(raw_of(params::kIndex<ParamId::inject_chirp_f0>, f0_Hz));
  set.set<ParamId::inject_chirp_f1>(raw_of(params::kIndex<ParamId::inject_chirp_f1>, f1_Hz));
  set.set<ParamId::inject_chirp_period>(raw_of(params::kIndex<ParamId::inject_chirp_period>, period));
  set.set<ParamId::inject_amplitude>(raw_of(params::kIndex<ParamId::inject_amplitude>, options_.amplitude_V));
  commit(set);
  run(static_cast<std::uint32_t>(settle * period), nullptr, nullptr, nullptr);
  const auto n = static_cast<std::size_t>(periods) * static_cast<std::size_t>(period);
  std::vector<double> d, u, e;
  d.reserve(n);
  u.reserve(n);
  e.reserve(n);
  run(static_cast<std::uint32_t>(n), &d, &u, &e);
  last_state_ = loop_->injection_state();
  if (last_state_ != app::InjectionState::running)
    throw std::runtime_error(
        fmt::format("the chirp stopped (state {}): lower the amplitude", static_cast<int>(last_state_)));
  return analyse_periodic(d, u, e, period, std::min(f0_Hz, f1_Hz), std::max(f0_Hz, f1_Hz));
}

FrfPoint model_point(const LoopModel& m, double f_Hz) {
  FrfPoint p;
  p.f_Hz = f_Hz;
  const std::complex<double> z = std::polar(1.0, 2.0 * std::numbers::pi * f_Hz * 1e-4);
  p.L = loop_gain(m, f_Hz);
  p.S = 1.0 / (1.0 + p.L);
  p.T = p.L * p.S;
  p.P = plant_response(m, f_Hz) / z;
  p.coherence_u = p.coherence_e = 1.0;
  return p;
}

}  // namespace hddservo::loop
