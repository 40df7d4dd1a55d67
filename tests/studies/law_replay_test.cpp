// The replay under another law (calibrate --law's model of a follower) against
// the platoon simulator: two routes to the same path, the simulator on a fine
// step and discontinuity-aware, the replay on calibrate's 0.05 s step behind
// the 10 Hz record of its leader.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "calibration_records.hpp"
#include "ccfm/core/error.hpp"
#include "ccfm/studies/replay.hpp"
#include "sim_helpers.hpp"

namespace ccfm {
namespace {

// The followers' law parameters in the order of the law's table.
std::vector<double> values_of(const Scenario& s, std::size_t i) {
  return std::visit(
      [&](const auto& lf) {
        std::vector<double> v;
        for (const auto& row : lf.law.parameters()) v.push_back(lf.params[i].*(row.member));
        return v;
      },
      *s.platoon.other_law());
}

void expect_replay_is_simulation(const std::string& toml, double tol) {
  const Scenario s = test::make_scenario(toml);
  const Record rec = simulate_record(toml);
  for (std::size_t i = 0; i < rec.pairs.size(); ++i) {
    const ObservedPair& p = rec.pairs[i];
    const double tau = s.platoon.follower(i + 1).tau;
    const Replay r = replay_follower(p, *s.platoon.other_law(), values_of(s, i), tau, {0, 0, 3.0, 0.05, 0, 0});
    ASSERT_TRUE(r.ok) << r.failure;
    ASSERT_EQ(r.position.size(), p.time.size() - r.first);
    double worst = 0;
    for (std::size_t k = 0; k < r.position.size(); ++k)
      worst = std::max(worst, std::abs(r.position[k] - p.follower_position[r.first + k]));
    EXPECT_LT(worst, tol) << p.label;
  }
}

const std::string kSim = "[simulation]\nstep = 0.005\nduration = 60\n";

TEST(LawReplay, IdmAndAccReplaysAreTheirSimulations) {
  // 1e-5 m: the 10 Hz interpolation of the leader (as for GHR's replay), far
  // below a record's noise; a wrong law or a wrong delay is metres off.
  expect_replay_is_simulation(std::string("[model]\nlaw = \"idm\"\n[leader]\n") + kDipLeader +
                                  "\n[[vehicle]]\na_max = 1.2\nb_comf = 1.8\nv0 = 30\ntime_headway = 1.2\ntau = 0.4\n"
                                  "[[vehicle]]\na_max = 0.9\nb_comf = 1.5\nv0 = 33\ntime_headway = 1.6\ntau = 0.7\n" +
                                  kSim,
                              1e-5);
  expect_replay_is_simulation(std::string("[model]\nlaw = \"acc\"\n[leader]\n") + kDipLeader +
                                  "\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\ntime_headway = 1.4\ntau = 0.3\n" + kSim,
                              1e-5);
}

TEST(LawReplay, AnUndelayedOwnSpeedIsTakenAtEachStage) {
  // a = alpha (V(s(t - tau)) - v(t)): the damping on the speed now (v_now) is
  // what each RK4 stage takes from its own stage speed. The second route is an
  // integration written here: behind a leader at constant speed (its record
  // is then exact between samples), the follower at its equilibrium until
  // t = 3 s and kicked by +1 m/s there, RK4 on a 1 ms grid that the delay
  // divides (the delayed values at half steps linear between grid points: an
  // O(h^2) = 1e-6 relative error, far below the tolerance).
  const double alpha = 0.8, vm = 33, sc = 25, w = 10, tau = 0.5, U = 15;
  auto V = [&](double s) { return 0.5 * vm * (std::tanh((s - sc) / w) + std::tanh(sc / w)); };
  double s_eq = sc;  // V(s_eq) = U, by bisection
  for (double a = 0, b = 200; b - a > 1e-13;) (V(s_eq = 0.5 * (a + b)) < U ? a : b) = s_eq;
  const Scenario law = test::make_scenario(
      "[model]\nlaw = \"custom\"\nacceleration = \"a * (0.5 * vm * (tanh((s - sc) / w) + tanh(sc / w)) - v_now)\"\n"
      "[model.parameters]\na = 0.8\nvm = 33\nsc = 25\nw = 10\n[leader]\nspeed = 15\n[[vehicle]]\ntau = 0.5\n");
  ObservedPair pair;
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.1 * k;
    pair.time.push_back(t);
    pair.leader_position.push_back(s_eq + U * t);
    pair.leader_speed.push_back(U);
    pair.follower_position.push_back(U * t);  // as observed: at equilibrium (only its past before 3 s is read)
    pair.follower_speed.push_back(U);
  }
  const Replay r = replay_follower(pair, *law.platoon.other_law(), values_of(law, 0), tau, {0, 0, 3.0, 0.05, 0, 1.0});
  ASSERT_TRUE(r.ok) << r.failure;
  // The reference, from t = 3 s.
  const double h = 1e-3;
  const auto D = static_cast<std::size_t>(std::lround(tau / h));
  std::vector<double> X{U * 3.0}, Uv{U + 1.0};
  auto delayed_x = [&](double j) {  // own position at grid index j (may be before the start, or half-integer)
    if (j < 0) return U * (3.0 + j * h);
    const auto k = static_cast<std::size_t>(j);
    const double f = j - static_cast<double>(k);
    return f == 0 ? X[k] : (1 - f) * X[k] + f * X[k + 1];
  };
  auto acc = [&](double t, double j, double v_now) {
    const double s = s_eq + U * (t - tau) - delayed_x(j - static_cast<double>(D));
    return alpha * (V(s) - v_now);
  };
  const auto steps = static_cast<std::size_t>(std::lround((40.0 - 3.0) / h));
  for (std::size_t n = 0; n < steps; ++n) {
    const double t = 3.0 + static_cast<double>(n) * h, j = static_cast<double>(n), u = Uv[n];
    const double k1 = acc(t, j, u), k2 = acc(t + h / 2, j + 0.5, u + h / 2 * k1);
    const double k3 = acc(t + h / 2, j + 0.5, u + h / 2 * k2), k4 = acc(t + h, j + 1, u + h * k3);
    X.push_back(X[n] + h / 6 * (u + 2 * (u + h / 2 * k1) + 2 * (u + h / 2 * k2) + (u + h * k3)));
    Uv.push_back(u + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4));
  }
  double worst = 0;
  for (std::size_t k = 0; k < r.position.size(); ++k) {
    const auto n = static_cast<std::size_t>(std::lround((pair.time[r.first + k] - 3.0) / h));
    worst = std::max(worst, std::abs(r.position[k] - X[n]));
  }
  EXPECT_LT(worst, 1e-5);
  // The kick is felt: the replay leaves the equilibrium path (and returns to it: a spacing policy).
  double away = 0;
  for (std::size_t k = 0; k < r.position.size(); ++k)
    away = std::max(away, std::abs(r.position[k] - pair.follower_position[r.first + k]));
  EXPECT_GT(away, 0.3);
}

TEST(LawReplay, WrongValuesAreNamed) {
  const Scenario s = test::make_scenario(std::string("[model]\nlaw = \"acc\"\n[leader]\n") + kDipLeader +
                                         "\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\ntime_headway = 1.4\ntau = 0.3\n" + kSim);
  const Record rec = simulate_record(std::string("[model]\nlaw = \"acc\"\n[leader]\n") + kDipLeader +
                                     "\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\ntime_headway = 1.4\ntau = 0.3\n" + kSim);
  const std::vector<double> three{0.2, 0.5, 2.0};
  EXPECT_THROW(replay_follower(rec.pairs[0], *s.platoon.other_law(), three, 0.3, {0, 0, 3.0, 0.05, 0, 0}), InputError);
}

}  // namespace
}  // namespace ccfm
