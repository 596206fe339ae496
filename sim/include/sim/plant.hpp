// The drive: rigid VCM/pivot body with LuGre pivot friction (eqs. 1-6), the resonance modes
// (eqs. 37-40) on the output, and the force disturbance d(t).
//
// Structure (the choice documented in docs/plant.md): the identified response is
// G_P * G_R1 * ... * G_R4. Friction acts on the rigid pivot body, whose velocity drives LuGre:
//   m ddx = u - h(x, dx, z) - d,   y = G_R1...G_R4 {x}  (head position, modes on the output).
//
// Numerics (docs/plant.md has the derivation and the measured convergence):
//  * The linear parts (rigid body with the viscous sigma2 term, and the modes) are integrated
//    exactly for a net force linear over each substep: matrix exponentials computed once at
//    construction (ZOH plus first-order-hold term). Friction off: one step per sample, exact.
//  * Friction on: each sample is split into equal substeps; a fine level (no longer than
//    numerics.max_substep_s) where velocity reverses with bristle activity or the Stribeck curve
//    changes along the sample, a coarse level (4x longer) elsewhere. Per substep:
//      1. predictor: the friction force extrapolated from the last two substeps -> velocity at the
//         middle and end of the substep;
//      2. bristles: dz/dt = v - alpha|v| z solved exactly in the travelled distance for alpha
//         frozen (Simpson mean in distance) over each half substep; a velocity reversal is located
//         inside the half step, so no sgn(0) and no kink error; stable for any step;
//      3. corrector: the velocities again from the resulting force, z shifted to first order;
//      4. the linear step with the mean and change of the friction force (Simpson mean of z, the
//         exact integral of dz for the sigma1 term).
//    Second order in the substep, no allocation per step.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "sim/disturbance.hpp"
#include "sim/linear_model.hpp"
#include "sim/params.hpp"

namespace hddservo::sim {

class Plant {
 public:
  static constexpr int kMaxModeStates = 2 * static_cast<int>(kMaxModes);

  // Validates params (std::runtime_error) and the period (std::invalid_argument).
  explicit Plant(const PlantParams& params, double sample_period_s = 1e-4);

  // Hold u_V over one sample period. Throws std::domain_error for a non-finite u_V.
  void advance(double u_V);
  // u varies linearly from u_begin_V to u_end_V over the period (a continuous-time drive such as
  // an analyser's sine, sampled finely). Same checks.
  void advance_ramp(double u_begin_V, double u_end_V);

  double time_s() const { return static_cast<double>(sample_count_) * sample_period_s_; }
  std::uint64_t sample_count() const { return sample_count_; }
  double sample_period_s() const { return sample_period_s_; }
  int substeps_per_sample() const { return levels_[0].substeps; }         // fine level
  int coarse_substeps_per_sample() const { return levels_[1].substeps; }  // coarse level
  std::uint64_t fine_sample_count() const { return fine_samples_; }       // samples run at the fine level

  double position_um() const;  // head position y (through the modes), no runout
  double rigid_position_um() const { return x_um_; }
  double velocity_um_s() const { return v_um_s_; }
  double bristle_z() const { return z_um_; }         // LuGre z in um
  double friction_V() const;                         // h = sigma0 z + sigma1 dz + sigma2 dx, now
  double disturbance_V() const { return d_now_V_; }  // d(t) now (noise + external)

  // A force disturbance added to d(t) from the next advance on (e.g. a step), held.
  void set_external_disturbance_V(double d_V);

  // Full state access, for analysers that start in a periodic steady state. mode_state has
  // mode_state_size() entries in the coordinates of linear_model(); z is the bristle state.
  int mode_state_size() const { return mode_states_; }
  Eigen::VectorXd mode_state() const;
  void set_state(double x_um, double v_um_s, double z_um, const Eigen::Ref<const Eigen::VectorXd>& mode_state);
  // The linear part this plant integrates exactly (state [x, v, modes], input the net force).
  const ContinuousModel& linear_model() const { return model_; }

  const PlantParams& params() const { return params_; }
  double bristle_alpha(double x_um, double v_um_s) const;  // alpha(x, dx) of eq. (4)/(6), 1/um
  // alpha(x, dx) |dx| of eq. (3)/(6): the bristle relaxation rate in 1/s.
  double bristle_rate_per_s(double x_um, double v_um_s) const;

 private:
  // Everything one substep length needs, precomputed.
  struct Level {
    int substeps = 1;
    double dt_s = 0, inv_dt = 0;
    // Rigid body over a substep and over half of one: [x v]' = Phi [x v]' + Gamma g + Gamma_slope dg.
    double phi[2][2]{}, gamma[2]{}, gamma_slope[2]{};
    double phi_half[2][2]{}, gamma_half[2]{}, gamma_slope_half[2]{};
    // Modes over the whole sample: q' = Phi_qq q + Phi_qx x0 + Phi_qv v0 + sum_j (G_j g_j + S_j dg_j),
    // packed column-major for fixed-size kernels.
    std::array<double, kMaxModeStates * kMaxModeStates> phi_qq{};
    std::array<double, kMaxModeStates> phi_qx{}, phi_qv{};
    std::vector<double> gamma_q, gamma_slope_q;  // substeps x mode_states
  };
  struct BristleHalf {
    double z, dz_dD, decay;
  };
  struct FrictionStep {
    double rest_mean_V, rest_change_V, z_end_um;
  };

  void build_level(Level& level, int substeps);
  void build_stribeck_table();
  static constexpr int kCoarseRatio = 4;  // coarse substep = 4 x fine substep
  static constexpr int kStribeckIntervals = 2048;
  static constexpr double kStribeckMaxR = 6.5;
  void advance_impl(double u_begin_V, double u_end_V);
  bool needs_fine_level(double drive_V) const;
  FrictionStep friction_substep(const Level& level, double x_um, double v_um_s, double z_um, double drive_V,
                                double drive_change_V);
  static BristleHalf bristle_along(double z, double sign, double distance_um, double alpha);
  BristleHalf bristle_half(double z, double alpha_begin, double alpha_end, double v_begin, double v_end,
                           double displacement_um, double duration_s, double x_um) const;
  template <int N>
  void update_modes(const Level& level, double x0_um, double v0_um_s);
  void check_finite_state() const;

  PlantParams params_;
  double sample_period_s_;
  int mode_states_ = 0;
  bool friction_on_ = false;
  bool modes_on_ = false;
  bool alpha_is_eq4_ = true;

  // Friction constants.
  double sigma0_ = 0, sigma1_ = 0, sigma2_ = 0, fc_ = 0, fs_minus_fc_ = 0, inv_dxs_ = 0;
  std::vector<double> stribeck_table_;  // 1/g and h d(1/g)/dr at the nodes
  double stribeck_scale_ = 0;           // table index per um/s
  double z_bound_um_ = 0;               // fs / sigma0 (Lemma 1)
  std::uint64_t change_sample_ = 0;     // friction.change_at_s as a sample index
  bool change_pending_ = false;
  void apply_friction_change();
  double alpha_from_override(double x_um, double v_um_s) const;
  inline double alpha_at(double x_um, double v_um_s) const;  // bristle_alpha, inlined in plant.cpp

  ContinuousModel model_;
  std::array<Level, 2> levels_;  // [0] fine, [1] coarse
  using ModeUpdate = void (Plant::*)(const Level&, double, double);
  ModeUpdate update_modes_ = nullptr;
  std::array<double, kMaxModeStates> output_q_{};
  double output_x_ = 1.0;
  std::vector<double> net_force_V_, net_force_change_V_;  // per substep of the current sample

  // State.
  double x_um_ = 0, v_um_s_ = 0, z_um_ = 0;
  std::array<double, kMaxModeStates> q_{};
  double friction_rest_V_ = 0;       // mean of sigma0 z + sigma1 dz over the last substep ...
  double friction_rest_prev_V_ = 0;  // ... and the one before: the predictor extrapolates them
  double alpha_begin_ = 0;           // alpha at the start of the next substep (the last one's end)
  bool alpha_begin_valid_ = false;
  std::uint64_t sample_count_ = 0;
  std::uint64_t fine_samples_ = 0;

  std::optional<BandLimitedNoise> force_noise_;
  double external_d_V_ = 0;
  double d_now_V_ = 0;
};

}  // namespace hddservo::sim
