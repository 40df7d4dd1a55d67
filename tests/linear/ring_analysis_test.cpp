// The ring's linear analysis (linear/ring_analysis.hpp) against what follows
// from the model by other routes: GHR's mode-k Hopf condition in closed form,
// Bando's delay-free OVM condition, the full loop's spectrum for identical cars,
// and the growth or decay of a small kick in the simulated ring.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "ccfm/core/error.hpp"
#include "ccfm/linear/ring_analysis.hpp"
#include "ccfm/model/laws/acc.hpp"
#include "ccfm/model/laws/ovm.hpp"
#include "ccfm/numerics/spectrum.hpp"
#include "ccfm/sim/simulate.hpp"

using namespace ccfm;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

namespace {

// A ring of these cars at its uniform flow (each car at its spacing, the road's speed solved).
SimulationCase ring_case(const Platoon& p, double length, std::optional<double> speed) {
  const RingFlow f = ring_flow(p, length, speed);
  std::vector<Vehicle> cars = p.followers();
  for (std::size_t i = 0; i < cars.size(); ++i)
    cars[i] = Vehicle(cars[i].alpha, cars[i].tau, f.spacing[i], cars[i].actuator_lag);
  Platoon q = p.other_law() ? Platoon(*p.other_law(), p.kappa(), cars) : Platoon(p.m(), p.l(), p.kappa(), cars);
  Road road{RoadKind::Ring, length, f.speed};
  return {std::move(q), LeaderProfile(ConstantSpeed{f.speed}), SimulationSettings{}, road};
}

Platoon ghr_ring(std::size_t N, double kappa, double tau, double lag = 0.0) {
  return Platoon(0.0, 1.0, kappa, std::vector<Vehicle>(N, Vehicle(1.0, tau, 1.0, lag)));
}

Platoon ovm_ring(std::vector<laws::Ovm::Params> params, std::vector<double> tau) {
  std::vector<Vehicle> vs;
  for (double t : tau) vs.emplace_back(1.0, t, 10.0);
  return Platoon(OtherLaw{LawFollowers<laws::Ovm>{{}, std::move(params)}}, 1.0, vs);
}

double rightmost_re(const SimulationCase& c) { return analyze_ring(c.platoon, c.road).rightmost_root.real(); }

// The value of x in [lo, hi] where f changes sign (f(lo) < 0 < f(hi)), by bisection to `rel`.
template <class F>
double bisect(F&& f, double lo, double hi, double rel = 1e-13) {
  for (int i = 0; i < 200 && hi - lo > rel * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

// GHR (m = 0, l = 1): beta* = kappa alpha / b with b = L / N. Mode k's pair
// crosses the axis at beta* tau = x / (2 sin x), x = pi k / N (docs/ring.md),
// with omega tau = x; the least of these is k = 1's, so mode 1 goes first.
TEST(RingAnalysis, GhrModesLoseStabilityWhereTheClosedFormSays) {
  const double tau = 0.8, L = 230.0;
  for (std::size_t N : {2u, 3u, 5u, 10u, 22u}) {
    const double b = L / static_cast<double>(N);
    for (std::size_t k = 1; k <= N / 2; ++k) {
      const double x = kPi * static_cast<double>(k) / static_cast<double>(N);  // NOLINT
      const double expected = x / (2 * std::sin(x));                           // beta* tau
      // The mode's own system, bisected on kappa (beta* = kappa / b).
      const double theta = 2 * kPi * static_cast<double>(k) / static_cast<double>(N);
      auto re = [&](double kappa) {
        const FollowerLoop loop = follower_loops(ghr_ring(N, kappa, tau), 10.0)[0];
        return characteristic_roots(ring_mode_system(loop, theta)).front().lambda.real();
      };
      // (These loops' headway is 1 m: beta* = kappa.)
      const double kappa_cr = bisect(re, 1e-3 / tau, 10 / tau);
      EXPECT_NEAR(kappa_cr * tau, expected, 1e-9 * expected) << "N = " << N << ", k = " << k;
      const FollowerLoop at = follower_loops(ghr_ring(N, kappa_cr, tau), 10.0)[0];
      const cd root = characteristic_roots(ring_mode_system(at, theta)).front().lambda;
      EXPECT_NEAR(std::abs(root.imag()) * tau, x, 1e-7) << "N = " << N << ", k = " << k;
    }
    // The whole ring's verdict flips at mode 1's threshold (the library's, which
    // the explorer draws, checked here against the bisection above).
    const double x1 = kPi / static_cast<double>(N), k1 = x1 / (2 * std::sin(x1)) * b / tau;
    EXPECT_NEAR(ghr_ring_boundary_beta_tau(N),
                bisect(
                    [&](double kappa) {
                      const FollowerLoop loop = follower_loops(ghr_ring(N, kappa, tau), 10.0)[0];
                      return characteristic_roots(ring_mode_system(loop, 2 * kPi / static_cast<double>(N)))
                          .front()
                          .lambda.real();
                    },
                    1e-3 / tau, 10 / tau) *
                    tau,
                1e-9)
        << N;
    const RingAnalysis below = analyze_ring(ring_case(ghr_ring(N, 0.99 * k1, tau), L, 10.0).platoon,
                                            ring_case(ghr_ring(N, 0.99 * k1, tau), L, 10.0).road);
    const SimulationCase above = ring_case(ghr_ring(N, 1.01 * k1, tau), L, 10.0);
    const RingAnalysis a = analyze_ring(above.platoon, above.road);
    EXPECT_TRUE(below.locally_stable) << N;
    EXPECT_FALSE(a.locally_stable) << N;
    EXPECT_EQ(a.critical_mode, 1u) << N;
    EXPECT_TRUE(a.identical);
    EXPECT_EQ(a.method, "wave_numbers");
    // The mode systems carry no spacing (GHR's continuum makes it neutral): the
    // one neutral root left is mode 0's, the ring's common speed.
    EXPECT_EQ(a.neutral_roots, 1u) << N;
  }
}

// Near onset the crests travel at U - b / (2 tau) in the road frame (omega tau = pi / N
// on theta = -2 pi / N): backwards relative to the cars, one car per 2 tau.
TEST(RingAnalysis, GhrWaveTravelsBackAtHalfACarPerDelay) {
  const std::size_t N = 22;
  const double tau = 1.0, L = 230.0, b = L / static_cast<double>(N), U = 8.0;
  const double x1 = kPi / static_cast<double>(N), k1 = x1 / (2 * std::sin(x1)) * b / tau;
  const SimulationCase c = ring_case(ghr_ring(N, k1 * (1 + 1e-9), tau), L, U);
  const RingAnalysis a = analyze_ring(c.platoon, c.road);
  ASSERT_TRUE(a.wave_speed);
  EXPECT_NEAR(*a.wave_speed, U - b / (2 * tau), 1e-6);
}

// Bando's OVM without delay: the uniform flow is stable iff V'(L/N) < alpha / (1 + cos(2 pi / N)).
TEST(RingAnalysis, DelayFreeOvmMeetsBandosCondition) {
  for (std::size_t N : {3u, 8u, 22u, 100u}) {
    const laws::Ovm::Params base{1.0, 16.8, 11.0, 5.0};
    const double L = 10.0 * static_cast<double>(N);  // spacing 10 m
    const double s = 10.0, sech = 1.0 / std::cosh((s - base.s_c) / base.w);
    const double Vp = base.v_max / (2 * base.w) * sech * sech;
    auto re = [&](double alpha) {
      laws::Ovm::Params p = base;
      p.alpha = alpha;
      // Stable (re < 0) at large alpha: bisect on -alpha's sign convention.
      return -rightmost_re(
          ring_case(ovm_ring(std::vector<laws::Ovm::Params>(N, p), std::vector<double>(N, 0.0)), L, std::nullopt));
    };
    const double alpha_cr = bisect(re, 0.05, 20.0);
    EXPECT_NEAR(alpha_cr, Vp * (1 + std::cos(2 * kPi / static_cast<double>(N))), 1e-9) << N;
  }
}

// The wave numbers and the full loop are two routes to one spectrum.
TEST(RingAnalysis, WaveNumbersAgreeWithTheFullLoop) {
  for (double tau : {0.0, 0.4}) {
    for (double lag : {0.0, 0.3}) {
      const std::size_t N = 7;
      laws::Ovm::Params p{1.3, 16.8, 11.0, 5.0};
      SimulationCase c =
          ring_case(ovm_ring(std::vector<laws::Ovm::Params>(N, p), std::vector<double>(N, tau)), 70.0, std::nullopt);
      if (lag > 0) {
        std::vector<Vehicle> cars = c.platoon.followers();
        for (Vehicle& v : cars) v = Vehicle(v.alpha, v.tau, v.headway, lag);
        c.platoon = Platoon(*c.platoon.other_law(), 1.0, cars);
      }
      const RingAnalysis a = analyze_ring(c.platoon, c.road);
      ASSERT_TRUE(a.identical);
      const std::vector<FollowerLoop> loops = follower_loops(c.platoon, c.road.speed);
      const std::vector<CharacteristicRoot> full = characteristic_roots(ring_system(loops));
      // The full loop's rightmost non-zero root (its one zero is the ring's length family).
      cd top;
      for (const auto& r : full)
        if (std::abs(r.lambda) > 1e-8) {
          top = r.lambda;
          break;
        }
      EXPECT_NEAR(a.rightmost_root.real(), top.real(), 1e-9) << tau << " " << lag;
      EXPECT_NEAR(a.rightmost_root.imag(), std::abs(top.imag()), 1e-9) << tau << " " << lag;
      // And the root is a zero of its mode's characteristic function.
      const double theta = 2 * kPi * static_cast<double>(a.critical_mode) / static_cast<double>(N);
      const double g = std::min(std::abs(ring_mode_function(loops[0], theta, a.rightmost_root)),
                                std::abs(ring_mode_function(loops[0], -theta, a.rightmost_root)));
      EXPECT_LT(g, 1e-10 * (1 + std::norm(a.rightmost_root)));
      // The heterogeneous route on the same cars, by a hair apart, finds the same mode.
      std::vector<laws::Ovm::Params> ps(N, p);
      ps[3].alpha *= 1 + 1e-9;
      SimulationCase h = ring_case(ovm_ring(ps, std::vector<double>(N, tau)), 70.0, std::nullopt);
      if (lag > 0) {
        std::vector<Vehicle> cars = h.platoon.followers();
        for (Vehicle& v : cars) v = Vehicle(v.alpha, v.tau, v.headway, lag);
        h.platoon = Platoon(*h.platoon.other_law(), 1.0, cars);
      }
      const RingAnalysis ha = analyze_ring(h.platoon, h.road);
      EXPECT_FALSE(ha.identical);
      EXPECT_EQ(ha.critical_mode, a.critical_mode) << tau << " " << lag;
      EXPECT_NEAR(ha.rightmost_root.real(), a.rightmost_root.real(), 1e-7);
      ASSERT_EQ(ha.wave_speed.has_value(), a.wave_speed.has_value());
      if (a.wave_speed) {
        EXPECT_NEAR(*ha.wave_speed, *a.wave_speed, 1e-6);
      }
    }
  }
}

namespace {
// Samples every `every` s: the largest |spacing - equilibrium| over the ring,
// and the magnitude of the spacings' Fourier coefficient at wave angle theta,
// |sum_n (y_n - s_n) e^{-i theta n}|: for identical cars it holds mode theta's
// roots alone (and its conjugate's, whose critical root has the same exponent),
// so it grows or decays at that rate without beating against the other modes.
class SpacingObserver : public Observer {
 public:
  SpacingObserver(std::vector<double> spacing, double theta, double every)
      : s_(std::move(spacing)), theta_(theta), every_(every) {}
  void step(const StepData& d) override {
    while (next_ <= d.t1) {
      double m = 0.0;
      cd f = 0.0;
      for (std::size_t i = 1; i < d.vehicles; ++i) {
        const double y = d.at(i - 1, next_).x - d.at(i, next_).x - s_[i - 1];
        m = std::max(m, std::abs(y));
        f += y * std::polar(1.0, -theta_ * static_cast<double>(i));
      }
      t.push_back(next_);
      envelope.push_back(m);
      mode.push_back(std::abs(f));
      next_ += every_;
    }
  }
  std::vector<double> t, envelope, mode;

 private:
  std::vector<double> s_;
  double theta_, every_, next_ = 0.0;
};

// The growth rate of a sampled series between two windows: the log of their
// maxima over the time between (the maxima of an oscillating envelope, a
// period or two wide, or of a smooth one).
double rate_between(const std::vector<double>& t, const std::vector<double>& v, double t1, double t2, double width) {
  auto peak = [&](double from) {
    double m = 0.0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] >= from && t[k] < from + width) m = std::max(m, v[k]);
    return m;
  };
  return std::log(peak(t2) / peak(t1)) / (t2 - t1);
}
}  // namespace

// A small kick grows or decays at the rightmost root's rate in the simulated
// ring. Identical cars: mode k's Fourier coefficient, on either side of the
// threshold. Heterogeneous cars: the envelope, on the stable side, where the
// slowest root outlives the others (on the unstable side several modes grow
// and their sum beats for longer than a test runs).
TEST(RingAnalysis, SimulatedKickFollowsTheRightmostRoot) {
  struct Case {
    std::vector<laws::Ovm::Params> p;
    std::vector<double> tau;
    std::vector<double> factors;  // of kappa_cr
  };
  // kappa scales every partial: from small kappa (unstable: alpha too weak for
  // V') the ring turns stable; the kick is run on either side of that threshold.
  const laws::Ovm::Params a{2.0, 16.8, 11.0, 10.0}, b{2.2, 15.0, 10.0, 9.0};
  const std::vector<Case> cases{
      {std::vector<laws::Ovm::Params>(10, a), std::vector<double>(10, 0.3), {0.8, 1.2}},
      {{a, b, a, a, b, a, b, b}, {0.3, 0.25, 0.3, 0.3, 0.25, 0.3, 0.25, 0.25}, {1.2}},
  };
  for (const Case& k : cases) {
    const SimulationCase base = ring_case(ovm_ring(k.p, k.tau), 10.5 * static_cast<double>(k.p.size()), std::nullopt);
    auto at_kappa = [&](double kappa) {
      SimulationCase c = base;
      c.platoon = base.platoon.with_kappa(kappa);
      return c;
    };
    auto re = [&](double kappa) { return rightmost_re(at_kappa(kappa)); };
    ASSERT_GT(re(0.4), 0.0);
    ASSERT_LT(re(1.2), 0.0);
    const double kappa_cr = bisect([&](double kappa) { return -re(kappa); }, 0.4, 1.2, 1e-3);
    for (double f : k.factors) {
      SimulationCase c = at_kappa(f * kappa_cr);
      const RingAnalysis an = analyze_ring(c.platoon, c.road);
      ASSERT_GT(an.omega, 0.0);
      c.simulation.duration = 150;
      c.simulation.step = 0.01;
      c.simulation.perturbation = Perturbation{1, 1e-4, 0.0, 0.0};
      const double theta = 2 * kPi * static_cast<double>(an.critical_mode) / static_cast<double>(k.p.size());
      SpacingObserver obs(an.spacing, theta, 0.02);
      const SimulationResult r = simulate(c, obs);
      ASSERT_EQ(r.stop.cause, StopCause::Completed) << r.stop.message;
      const double width = 2 * 2 * kPi / an.omega;  // two periods
      const double measured = an.identical ? rate_between(obs.t, obs.mode, 60.0, 140.0, 1.0)
                                           : rate_between(obs.t, obs.envelope, 60.0, 140.0, width);
      // Agreement to 1% of the rate: the series' maxima sit on the 0.02 s
      // sampling grid, and the next root's share decays as e^{-gap t}.
      EXPECT_NEAR(measured, an.rightmost_root.real(), 0.01 * std::abs(an.rightmost_root.real()))
          << (an.identical ? "identical" : "heterogeneous") << ", kappa = " << f << " kappa_cr";
    }
  }
}

TEST(RingFlow, SolvesForTheSpeedAtWhichSpacingsSumToTheLength) {
  // OVM's s*(v) = s_c + w atanh(2 v / v_max - tanh(s_c / w)): the flow at spacing L / N.
  const laws::Ovm::Params p{1.0, 16.8, 11.0, 5.0};
  const RingFlow f =
      ring_flow(ovm_ring(std::vector<laws::Ovm::Params>(22, p), std::vector<double>(22, 0.0)), 230.0, std::nullopt);
  EXPECT_NEAR(f.speed, laws::bando_velocity(p.v_max, p.s_c, p.w, 230.0 / 22), 1e-12);
  for (double s : f.spacing) EXPECT_NEAR(s, 230.0 / 22, 1e-12);
  // Heterogeneous: the spacings at the common speed sum to L.
  const laws::Ovm::Params q{1.0, 14.0, 9.0, 4.0};
  const RingFlow h = ring_flow(ovm_ring({p, q, p}, {0.0, 0.0, 0.0}), 31.0, std::nullopt);
  double sum = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const laws::Ovm::Params& pi = i == 1 ? q : p;
    EXPECT_NEAR(laws::bando_velocity(pi.v_max, pi.s_c, pi.w, h.spacing[i]), h.speed, 1e-9);
    sum += h.spacing[i];
  }
  EXPECT_NEAR(sum, 31.0, 1e-12);
  // GHR needs its speed; another law refuses one; a ring too long for any flow is refused.
  EXPECT_THROW(ring_flow(ghr_ring(3, 1.0, 0.5), 30.0, std::nullopt), ValidationError);
  EXPECT_THROW(ring_flow(ovm_ring({p}, {0.0}), 30.0, 5.0), ValidationError);
  // (OVM's s* grows without bound as v nears V(inf): any length has a flow. ACC's is s0 + h v.)
  const Platoon acc(OtherLaw{LawFollowers<laws::Acc>{{}, {{0.4, 0.7, 5.0, 1.2}}}}, 1.0, {Vehicle(1.0, 0.3, 10.0)});
  EXPECT_THROW(ring_flow(acc, 1e6, std::nullopt), ValidationError);
  EXPECT_THROW(ring_flow(acc, 1.0, std::nullopt), ValidationError);  // shorter than s0
}

// Past 128 modes most are followed by Newton from sampled ones: the result is
// the spectrum engine's on every mode.
TEST(RingAnalysis, ManyModesFollowedByNewtonMatchEveryModesSpectrum) {
  const std::size_t N = 300;
  for (double tau : {0.0, 0.3}) {
    const laws::Ovm::Params p{1.3, 16.8, 11.0, 5.0};
    const SimulationCase c = ring_case(ovm_ring(std::vector<laws::Ovm::Params>(N, p), std::vector<double>(N, tau)),
                                       10.2 * static_cast<double>(N), std::nullopt);
    const RingAnalysis a = analyze_ring(c.platoon, c.road);
    const FollowerLoop loop = follower_loops(c.platoon, c.road.speed)[0];
    double best = -1e300;
    std::size_t best_k = 0;
    for (std::size_t k = 0; k <= N / 2; ++k) {
      for (const auto& r :
           characteristic_roots(ring_mode_system(loop, 2 * kPi * static_cast<double>(k) / static_cast<double>(N))))
        if (std::abs(r.lambda) > 1e-8) {
          if (r.lambda.real() > best) best = r.lambda.real(), best_k = k;
          break;
        }
    }
    EXPECT_EQ(a.critical_mode, best_k) << tau;
    EXPECT_NEAR(a.rightmost_root.real(), best, 1e-10) << tau;
  }
}

// A long heterogeneous ring is continued from the ring of mean cars: the same
// root and mode as the full loop's spectrum.
TEST(RingAnalysis, ContinuationFromTheMeanRingMatchesTheFullLoop) {
  const laws::Ovm::Params a{1.3, 16.8, 11.0, 5.0}, b{1.5, 15.0, 10.0, 6.0}, c{1.2, 17.5, 11.5, 5.5};
  for (std::size_t N : {12u, 16u}) {
    std::vector<laws::Ovm::Params> ps;
    std::vector<double> taus;
    for (std::size_t i = 0; i < N; ++i) {
      ps.push_back(i % 3 == 0 ? a : i % 3 == 1 ? b : c);
      taus.push_back(i % 2 ? 0.3 : 0.25);
    }
    const SimulationCase ring = ring_case(ovm_ring(ps, taus), 10.5 * static_cast<double>(N), std::nullopt);
    const RingAnalysis full = analyze_ring(ring.platoon, ring.road, {.full_loop_up_to = 1000});
    const RingAnalysis cont = analyze_ring(ring.platoon, ring.road, {.full_loop_up_to = 0});
    EXPECT_EQ(full.method, "full_loop");
    EXPECT_EQ(cont.method, "continuation");
    EXPECT_NEAR(cont.rightmost_root.real(), full.rightmost_root.real(), 1e-9) << N;
    EXPECT_NEAR(cont.rightmost_root.imag(), full.rightmost_root.imag(), 1e-9) << N;
    EXPECT_EQ(cont.critical_mode, full.critical_mode) << N;
    ASSERT_TRUE(cont.wave_speed && full.wave_speed);
    EXPECT_NEAR(*cont.wave_speed, *full.wave_speed, 1e-6) << N;
  }
}

// N = 1: a car following its own image one lap ahead, whose spacing is L for
// ever: only mode 0, lambda + alpha e^{-lambda tau} = 0 for OVM. N = 2: modes
// 0 and 1, as the full loop has them.
TEST(RingAnalysis, OneAndTwoCarRings) {
  const laws::Ovm::Params p{1.3, 16.8, 11.0, 5.0};
  SimulationCase one = ring_case(ovm_ring({p}, {0.4}), 10.5, std::nullopt);
  const RingAnalysis a1 = analyze_ring(one.platoon, one.road);
  EXPECT_EQ(a1.critical_mode, 0u);
  EXPECT_FALSE(a1.wave_speed.has_value());
  const cd l = a1.rightmost_root;
  EXPECT_LT(std::abs(l + 1.3 * std::exp(-l * 0.4)), 1e-12);
  one.simulation.duration = 20;
  one.simulation.perturbation = Perturbation{1, 1.0, 0.0, 0.0};
  SpacingObserver obs(a1.spacing, 0.0, 0.5);
  ASSERT_EQ(simulate(one, obs).stop.cause, StopCause::Completed);
  for (double e : obs.envelope) EXPECT_LT(e, 1e-9);  // the spacing never moves

  const SimulationCase two = ring_case(ovm_ring({p, p}, {0.4, 0.4}), 21.0, std::nullopt);
  const RingAnalysis a2 = analyze_ring(two.platoon, two.road);
  const std::vector<FollowerLoop> loops = follower_loops(two.platoon, two.road.speed);
  for (const auto& r : characteristic_roots(ring_system(loops)))
    if (std::abs(r.lambda) > 1e-8) {
      EXPECT_NEAR(a2.rightmost_root.real(), r.lambda.real(), 1e-10);
      break;
    }
}
