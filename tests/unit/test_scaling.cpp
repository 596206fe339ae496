// docs/scaling.md, checked: in every paper scenario, with both controllers, each signal of the
// loop stays well inside its Q format (at least 4x headroom), so nothing saturates by accident.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "app/servo_loop.hpp"
#include "double_integrator.hpp"
#include "params/scenarios.hpp"

namespace {
using namespace hddservo;

struct Peak {
  const char* signal;
  double range;  // largest magnitude the Q format holds
  double peak = 0;
  void see(double v) { peak = std::max(peak, std::abs(v)); }
};

TEST(Scaling, EverySignalKeepsFourfoldHeadroomInThePaperScenarios) {
  for (int controller : {1, 2}) {
    for (const auto& scenario : params::kScenarios) {
      auto set = params::default_params();
      params::apply_scenario(set, scenario.scenario);
      set.set<params::ParamId::controller>(controller);
      app::ServoLoop loop;
      ASSERT_EQ(loop.stage(set).status, params::ParamStatus::ok);
      testing_support::DoubleIntegrator plant;
      Peak x{"x_um", 128}, v{"v_um_s", 131072}, xd{"x_d_um", 128}, dxd{"dx_d_um_s", 131072}, ddxd{"ddx_d_um_s2", 5.4e8},
          e{"e_um", 128}, r{"r_um_s", 131072}, ddxr{"ddx_r_um_s2", 5.4e8}, u{"u_V", 16}, sig{"sigma_hat", 7.8e-3},
          m{"m_hat", 9.5e-7}, phi{"phi_hat", 16}, w{"W_hat_i", 2};  // W^: saturates at c 2^2 >= 2 V (nn_weights.hpp)
      double u_held = 0;
      for (int k = 0; k < 15000; ++k) {
        const std::int16_t dac = loop.step(plant.adc_counts());
        const auto& s = loop.last();
        x.see(std::ldexp(s.x.raw, -24));
        v.see(std::ldexp(s.v.raw, -14));
        xd.see(std::ldexp(s.ref.x_d.raw, -24));
        dxd.see(std::ldexp(s.ref.dx_d.raw, -14));
        ddxd.see(std::ldexp(s.ref.ddx_d.raw, -2));
        e.see(std::ldexp(s.e.raw, -24));
        u.see(std::ldexp(loop.nn().signals().u_unsaturated.raw, -27));
        if (controller == 2) {
          r.see(std::ldexp(s.r.raw, -14));
          ddxr.see(std::ldexp(loop.nn().signals().ddx_r.raw, -2));
          const auto& est = loop.nn().estimates();
          sig.see(std::ldexp(static_cast<double>(est.sigma_hat.raw), -70));
          m.see(std::ldexp(static_cast<double>(est.m_hat.raw), -83));
          phi.see(std::ldexp(static_cast<double>(est.phi_hat.raw), -59));
          for (std::size_t n = 0; n < est.w_scaled.size(); ++n)
            w.see(std::ldexp(static_cast<double>(est.w_hat(n).raw), -59));
        } else {
          u.see(std::ldexp(loop.pid().signals().u_unsaturated.raw, -27));
        }
        plant.advance(u_held);
        u_held = dac * 5.0 / 32768;
      }
      for (const Peak& p : {x, v, xd, dxd, ddxd, e, r, ddxr, u, sig, m, phi, w}) {
        std::printf("%s %-8s %-12s peak %10.4g  range %10.4g  headroom %8.1fx\n", controller == 1 ? "pid" : "nn ",
                    std::string(scenario.name).c_str(), p.signal, p.peak, p.range,
                    p.peak > 0 ? p.range / p.peak : INFINITY);
        EXPECT_LT(p.peak * 4, p.range) << p.signal << " in " << scenario.name;
      }
    }
  }
}

}  // namespace
