// A platoon under another law than GHR (the linear constant-time-headway ACC
// law, laws/acc.hpp) through the simulator and the analysis, against what
// follows from the law alone: it is linear in (s, v, dv), so a leader's small
// sinusoid reaches follower i with the amplitude prod_j |H_j(jw)| written out
// by hand, and a leader's speed step leaves every follower at the spacing
// policy's s0 + h U1.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/law_linearisation.hpp"
#include "ccfm/model/laws/acc.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/simulate.hpp"

using namespace ccfm;
using cd = std::complex<double>;

namespace {

const std::vector<laws::Acc::Params> kDrivers{{0.4, 0.7, 5.0, 1.2}, {0.25, 0.5, 4.0, 1.6}, {0.6, 0.9, 6.0, 0.9}};
const std::vector<double> kTau{0.4, 0.6, 0.3};

// The platoon at its equilibrium behind a leader at U0, kappa scaling the law.
SimulationCase acc_case(LeaderProfile leader, double U0, double kappa, Method method, double step, double duration) {
  std::vector<Vehicle> vs;
  for (std::size_t i = 0; i < kDrivers.size(); ++i)
    vs.emplace_back(1.0, kTau[i], kDrivers[i].s0 + kDrivers[i].time_headway * U0);
  Platoon p(OtherLaw{LawFollowers<laws::Acc>{{}, kDrivers}}, kappa, vs);
  SimulationSettings s;
  s.method = method;
  s.step = step;
  s.duration = duration;
  s.sample_every = 0.05;
  return {std::move(p), std::move(leader), s};
}

// H of follower i written from the law: E (k k2 jw + k k1) / (-w^2 + E (k (k2 + k1 h) jw + k k1)).
cd hand_transfer(const laws::Acc::Params& p, double tau, double kappa, double w) {
  const cd jw(0, w), E = std::exp(-jw * tau);
  return E * kappa * (p.k2 * jw + p.k1) / (jw * jw + E * kappa * ((p.k2 + p.k1 * p.time_headway) * jw + p.k1));
}

}  // namespace

// The loops the analysis builds: at s0 + h U, the partials kappa (k1, -k1 h, k2).
TEST(LawPlatoon, LoopsAreAtThePolicySpacingWithKappaScaling) {
  const SimulationCase c = acc_case(LeaderProfile(ConstantSpeed{20.0}), 20.0, 1.5, Method::Rk4, 0.01, 10);
  const std::vector<FollowerLoop> loops = follower_loops(c.platoon, 20.0);
  ASSERT_EQ(loops.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& p = kDrivers[i];
    EXPECT_DOUBLE_EQ(loops[i].d.s, 1.5 * p.k1);
    EXPECT_DOUBLE_EQ(loops[i].d.v, -1.5 * p.k1 * p.time_headway);
    EXPECT_DOUBLE_EQ(loops[i].d.dv, 1.5 * p.k2);
    EXPECT_EQ(loops[i].tau, kTau[i]);
    for (double w : {0.1, 0.5, 2.0})
      EXPECT_LE(std::abs(speed_transfer(loops[i], {0, w}) - hand_transfer(p, kTau[i], 1.5, w)), 1e-14);
  }
  // A parameter out of its table's range is refused with the field named.
  auto bad = kDrivers;
  bad[1].k1 = -0.1;
  try {
    Platoon(OtherLaw{LawFollowers<laws::Acc>{{}, bad}}, 1.0, c.platoon.followers());
    FAIL() << "k1 < 0 accepted";
  } catch (const ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle.2.k1"), std::string::npos) << e.what();
  }
}

// A sinusoid of 0.05 m/s on the leader: after the transient, each follower's
// speed oscillates with amplitude 0.05 prod_{j<=i} |H_j(jw)| and its phase
// (the law is linear: no amplitude dependence). Amplitude and phase are fitted
// over the last 10 periods (80 samples per period, so sine and cosine are
// exactly orthogonal). Measured: 1.2e-10 to 3.2e-10 of the amplitude (rk4 at
// 0.01 s and the transient's remainder); 1e-8 relative.
TEST(LawPlatoon, SimulatedResponseToASinusoidIsTheTransferFunction) {
  const double U = 20.0, A = 0.05, P = 4.0, w = 2 * std::numbers::pi / P, kappa = 1.2;
  const SimulationCase c = acc_case(LeaderProfile(SineSpeed{U, A, P}), U, kappa, Method::Rk4, 0.01, 240);
  TrajectoryRecorder rec(0.05);
  const SimulationResult r = simulate(c, rec);
  ASSERT_EQ(r.stop.cause, StopCause::Completed) << r.stop.message;
  const std::size_t V = rec.vehicles(), rows = rec.time.size(), per = 80, start = rows - 10 * per;
  cd expected = A * cd(0, -1);  // the leader's A sin(wt) as the phasor of e^{jwt}: -jA
  for (std::size_t i = 1; i < V; ++i) {
    expected *= hand_transfer(kDrivers[i - 1], kTau[i - 1], kappa, w);
    double a = 0, b = 0;
    for (std::size_t k = start; k < rows; ++k) {
      const double t = rec.time[k], du = rec.speed[k * V + i] - U;
      a += du * std::cos(w * t);
      b += du * std::sin(w * t);
    }
    // du = Re(z e^{jwt}) = Re z cos - Im z sin: fitted z = (2/N)(a - j b).
    const cd fitted = 2.0 / static_cast<double>(rows - start) * cd(a, -b);
    EXPECT_LE(std::abs(fitted - expected), 1e-8 * std::abs(expected)) << "follower " << i;
  }
}

// A leader's step from 20 to 14 m/s: the spacing each follower settles to is
// its policy's s0 + h * 14, reached to 1e-7 m (measured: 3e-11 rk4, 2e-12 adaptive,
// 1.3e-8 euler, the slowest to settle), whichever method steps it
// (rk4; adaptive; euler at a smaller step, first order but at the same rest).
TEST(LawPlatoon, SpeedStepSettlesAtThePolicySpacing) {
  for (Method method : {Method::Rk4, Method::Adaptive, Method::Euler}) {
    const double step = method == Method::Euler ? 0.002 : 0.01;
    const SimulationCase c = acc_case(LeaderProfile(SpeedStep{14.0, 20.0, 5.0}), 20.0, 1.0, method, step, 300);
    TrajectoryRecorder rec(0.05);
    const SimulationResult r = simulate(c, rec);
    ASSERT_EQ(r.stop.cause, StopCause::Completed) << r.stop.message;
    const std::size_t V = rec.vehicles(), last = rec.time.size() - 1;
    for (std::size_t i = 1; i < V; ++i) {
      const double spacing = rec.position[last * V + i - 1] - rec.position[last * V + i];
      EXPECT_NEAR(spacing, kDrivers[i - 1].s0 + kDrivers[i - 1].time_headway * 14.0, 1e-7)
          << to_string(method) << " follower " << i;
      EXPECT_NEAR(rec.speed[last * V + i], 14.0, 1e-7);
    }
  }
}

// The wavefront engine runs every law (tests/wavefront_test.cpp checks it
// against the row-by-row engine); Auto picks it for this platoon.
TEST(LawPlatoon, AutoStepsALawOnTheWavefrontEngine) {
  const SimulationCase c = acc_case(LeaderProfile(ConstantSpeed{20.0}), 20.0, 1.0, Method::Rk4, 0.01, 5);
  EXPECT_TRUE(wavefront_applies(c));
  NullObserver obs;
  EXPECT_EQ(simulate(c, obs, nullptr, Engine::Wavefront).stop.cause, StopCause::Completed);
}
