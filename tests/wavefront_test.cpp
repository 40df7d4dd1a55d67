// The wavefront engine against the row-by-row steppers: the same arithmetic in
// another loop order, so every row of every vehicle must agree bit for bit,
// and so must the stop event, the metrics and the sampled trajectory,
// including runs the model breaks down in (the block is then replayed).
#include <gtest/gtest.h>

#include <map>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/simulate.hpp"
#include "sim_helpers.hpp"

using namespace ccfm;

namespace {

// Every row (t, x, u, a) of every vehicle, from either engine.
struct AllRows : BlockObserver {
  std::vector<double> t;
  std::vector<std::vector<double>> x, u, a;  // [vehicle][row]
  BlockInfo info{};
  std::vector<std::vector<double>> bx, bu, ba;  // the open block
  explicit AllRows(std::size_t vehicles)
      : x(vehicles), u(vehicles), a(vehicles), bx(vehicles), bu(vehicles), ba(vehicles) {}
  void start(const StepData& s) override { add(s.t1, s.x1, s.u1, s.a1); }
  void step(const StepData& s) override { add(s.t1, s.x1, s.u1, s.a1); }
  void add(double tt, const double* xs, const double* us, const double* as) {
    t.push_back(tt);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i].push_back(xs[i]);
      u[i].push_back(us[i]);
      a[i].push_back(as[i]);
    }
  }
  void begin_block(const BlockInfo& b) override { info = b; }
  void vehicle_block(const VehicleBlock& v) override {
    bx[v.vehicle].assign(v.x + 1, v.x + 1 + info.steps);
    bu[v.vehicle].assign(v.u + 1, v.u + 1 + info.steps);
    ba[v.vehicle].assign(v.a + 1, v.a + 1 + info.steps);
  }
  void commit_block() override {
    for (std::size_t k = 1; k <= info.steps; ++k) t.push_back(info.t[k]);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i].insert(x[i].end(), bx[i].begin(), bx[i].end());
      u[i].insert(u[i].end(), bu[i].begin(), bu[i].end());
      a[i].insert(a[i].end(), ba[i].begin(), ba[i].end());
    }
  }
  void discard_block() override { info.steps = 0; }
};

struct Run {
  SimulationResult result;
  AllRows rows;
  RunMetrics metrics;
  TrajectoryRecorder samples{0.1};
};

void run(const Scenario& s, Engine engine, Run& r) {
  MetricsObserver m(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
  ObserverList all({&r.rows, &m, &r.samples});
  r.result = simulate(s, all, nullptr, engine);
  r.metrics = m.result();
}

// The row-by-row engine's output for euler holds a[k - 1] over step k; its
// rows then carry the acceleration of the step's start. Compare like with like.
void compare(const std::string& toml, const std::string& what, StopCause& cause) {
  SCOPED_TRACE(what);
  const Scenario s = parse_scenario(toml, what, {}, CCFM_TEST_DATA_DIR);
  ASSERT_TRUE(wavefront_applies(s));
  const std::size_t n1 = s.platoon.size() + 1;
  Run rows{{}, AllRows(n1), {}}, wave{{}, AllRows(n1), {}};
  run(s, Engine::RowByRow, rows);
  run(s, Engine::Wavefront, wave);
  EXPECT_EQ(rows.result.stop.cause, wave.result.stop.cause);
  EXPECT_EQ(rows.result.stop.time, wave.result.stop.time);
  EXPECT_EQ(rows.result.stop.vehicle, wave.result.stop.vehicle);
  EXPECT_EQ(rows.result.stop.message, wave.result.stop.message);
  EXPECT_EQ(rows.result.steps, wave.result.steps);
  EXPECT_EQ(rows.result.final_time, wave.result.final_time);
  EXPECT_EQ(rows.result.history_rows, wave.result.history_rows);
  EXPECT_EQ(rows.result.final_position, wave.result.final_position);
  EXPECT_EQ(rows.result.final_speed, wave.result.final_speed);
  ASSERT_EQ(rows.rows.t, wave.rows.t);
  const bool euler = s.simulation.method == Method::Euler;
  for (std::size_t i = 0; i < n1; ++i) {
    EXPECT_EQ(rows.rows.x[i], wave.rows.x[i]) << "vehicle " << i;
    EXPECT_EQ(rows.rows.u[i], wave.rows.u[i]) << "vehicle " << i;
    // Euler's StepData holds the step's starting acceleration at both ends; the wavefront's rows hold each row's own.
    if (!euler) {
      EXPECT_EQ(rows.rows.a[i], wave.rows.a[i]) << "vehicle " << i;
    }
  }
  EXPECT_EQ(rows.samples.time, wave.samples.time);
  EXPECT_EQ(rows.samples.position, wave.samples.position);
  EXPECT_EQ(rows.samples.speed, wave.samples.speed);
  EXPECT_EQ(rows.samples.acceleration, wave.samples.acceleration);
  ASSERT_EQ(rows.metrics.vehicles.size(), wave.metrics.vehicles.size());
  EXPECT_EQ(rows.metrics.final_time, wave.metrics.final_time);
  EXPECT_EQ(rows.metrics.platoon_settling_time, wave.metrics.platoon_settling_time);
  for (std::size_t i = 0; i < rows.metrics.vehicles.size(); ++i) {
    const VehicleMetrics &p = rows.metrics.vehicles[i], &q = wave.metrics.vehicles[i];
    EXPECT_EQ(p.settling_time, q.settling_time) << i;
    EXPECT_EQ(p.peak_relative_speed, q.peak_relative_speed) << i;
    EXPECT_EQ(p.window_amplitude, q.window_amplitude) << i;
    EXPECT_EQ(p.min_headway, q.min_headway) << i;
    EXPECT_EQ(p.max_headway, q.max_headway) << i;
    EXPECT_EQ(p.final_headway, q.final_headway) << i;
  }
  cause = wave.result.stop.cause;
}

StopCause expect_same(const std::string& toml, const std::string& what) {
  StopCause cause = StopCause::Interrupted;
  compare(toml, what, cause);
  return cause;
}

// n followers with parameters cycling through the given lists.
std::string platoon(std::size_t n, const std::string& method, double step, double duration,
                    const std::vector<double>& alphas, const std::vector<double>& taus, const std::string& leader,
                    const std::string& extra = "", const std::vector<double>& lags = {}) {
  std::string t = "m = 2\nl = 1\n" + leader;
  for (std::size_t k = 0; k < n; ++k) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "[[vehicle]]\nalpha = %.17g\ntau = %.17g\nheadway = 20\n", alphas[k % alphas.size()],
                  taus[k % taus.size()]);
    t += buf;
    if (!lags.empty()) {
      std::snprintf(buf, sizeof buf, "actuator_lag = %.17g\n", lags[k % lags.size()]);
      t += buf;
    }
  }
  char sim[300];
  std::snprintf(sim, sizeof sim, "[simulation]\nmethod = \"%s\"\nstep = %.17g\nduration = %.17g\n%s", method.c_str(),
                step, duration, extra.c_str());
  return t + sim;
}

const std::string kSine = "[leader]\nspeed = 10\nprofile = \"sine\"\namplitude = 0.5\nperiod = 31.41592653589793\n";
const std::string kDip = "[leader]\nspeed = 10\nprofile = \"dip\"\ndepth = 2\nduration = 5\ntime = 1\n";

}  // namespace

TEST(Wavefront, HeterogeneousPlatoonsAgreeBitForBit) {
  for (const std::string method : {"rk4", "euler"}) {
    // Delays that the step divides (rows and midpoints) and that it does not (interpolated), several blocks long.
    expect_same(platoon(12, method, 0.01, 30, {0.15, 0.2, 0.25}, {0.3, 0.4, 0.5}, kSine, "start = \"cruise\"\n"),
                method + " sine, delays on the grid");
    expect_same(platoon(9, method, 0.01, 20, {0.3, 0.45}, {0.4488, 0.3137, 0.52}, kDip), method + " dip, off-grid");
  }
}

namespace {
// n followers under `law`, each with the parameters of one of the `drivers`
// (TOML lines) in turn, the delays cycling through `taus`.
std::string law_platoon(const std::string& law, std::size_t n, const std::string& method, double step, double duration,
                        const std::vector<std::string>& drivers, const std::vector<double>& taus,
                        const std::vector<double>& lags = {}) {
  std::string t = "[model]\nlaw = \"" + law + "\"\n";
  if (law == "custom")
    t += "acceleration = \"k1*(s - s0 - th*v) + k2*dv + c*tanh((s - 30)/8)\"\n"
         "[model.parameters]\nk1 = 0.2\nk2 = 0.6\ns0 = 4\nth = 1.4\nc = 0.1\n";
  t += "[leader]\nspeed = 20\nprofile = \"dip\"\ndepth = 3\nduration = 4\ntime = 1\n";
  for (std::size_t k = 0; k < n; ++k) {
    char buf[100];
    std::snprintf(buf, sizeof buf, "[[vehicle]]\ntau = %.17g\n", taus[k % taus.size()]);
    t += buf + drivers[k % drivers.size()] + "\n";
    if (!lags.empty()) {
      std::snprintf(buf, sizeof buf, "actuator_lag = %.17g\n", lags[k % lags.size()]);
      t += buf;
    }
  }
  char sim[200];
  std::snprintf(sim, sizeof sim, "[simulation]\nmethod = \"%s\"\nstep = %.17g\nduration = %.17g\n", method.c_str(),
                step, duration);
  return t + sim;
}
}  // namespace

// Every law runs on the wavefront engine through its kernel (law.hpp), the
// same function the row-by-row steppers call: the two engines agree bit for
// bit, in the kernels' vectorised loops too (src/sim/wavefront/ is built without FMA
// contraction). IDM with delta = 4 (multiplications) and 3.5 (pow); a custom
// law; delays on and off the grid; lags; and a string-unstable OVM platoon
// that collides.
TEST(Wavefront, EveryLawAgreesBitForBitWithTheRowByRowEngine) {
  const std::map<std::string, std::vector<std::string>> drivers{
      {"acc", {"k1 = 0.2\nk2 = 0.6\ns0 = 4\ntime_headway = 1.4", "k1 = 0.3\nk2 = 0.4\ns0 = 5\ntime_headway = 1.1"}},
      {"ovm", {"alpha = 2\nv_max = 33\ns_c = 25\nw = 10", "alpha = 1.5\nv_max = 30\ns_c = 20\nw = 8"}},
      {"fvdm",
       {"alpha = 1\nlambda = 0.5\nv_max = 33\ns_c = 25\nw = 10",
        "alpha = 0.8\nlambda = 0.3\nv_max = 30\ns_c = 22\nw = 9"}},
      {"idm",
       {"a_max = 1.2\nb_comf = 1.8\nv0 = 30\ntime_headway = 1.2\ns0 = 3",
        "a_max = 1.0\nb_comf = 1.5\nv0 = 33\ntime_headway = 1.5\ns0 = 2\ndelta = 3.5"}},
      {"custom", {"k1 = 0.2", "k1 = 0.25\nk2 = 0.5"}},
  };
  for (const auto& [law, d] : drivers)
    for (const std::string method : {"rk4", "euler"}) {
      EXPECT_EQ(expect_same(law_platoon(law, 9, method, 0.01, 14, d, {0.3, 0.45}), law + " " + method),
                StopCause::Completed);
      expect_same(law_platoon(law, 7, method, 0.01, 10, d, {0.4488, 0.3137}, {0.1, 0.0, 0.2}),
                  law + " " + method + ", off-grid delays and lags");
    }
  // Bando's V steepest at the equilibrium (V' = 1.65 > alpha / 2) and a long
  // delay: the dip grows down the platoon until a headway closes.
  for (const std::string method : {"rk4", "euler"})
    EXPECT_EQ(expect_same(law_platoon("ovm", 12, method, 0.01, 80, {"alpha = 1\nv_max = 33\ns_c = 20\nw = 10"}, {0.9}),
                          "ovm collision " + method),
              StopCause::Collision);
}

TEST(Wavefront, ManyDistinctDelaysAndActuatorLags) {
  std::vector<double> taus;
  for (int k = 0; k < 40; ++k) taus.push_back(0.3 + 0.0071 * k);  // more groups than the span table holds
  expect_same(platoon(40, "rk4", 0.02, 12, {0.2, 0.3}, taus, kDip), "rk4, 40 delays");
  expect_same(platoon(10, "rk4", 0.01, 15, {0.2, 0.3}, {0.3, 0.45}, kDip, "", {0.1, 0.0, 0.2}), "rk4 with lags");
  expect_same(platoon(10, "euler", 0.01, 15, {0.2, 0.3}, {0.3, 0.45}, kDip, "", {0.1, 0.0, 0.2}), "euler with lags");
  // Euler rounds a delay shorter than half a step to none: the law reads the row being written.
  expect_same(platoon(5, "euler", 0.1, 20, {0.3}, {0.04, 0.3}, kDip), "euler, d = 0");
}

TEST(Wavefront, BreakdownsStopWhereTheRowByRowEngineStops) {
  // Past the stability boundary the oscillation grows until a headway closes:
  // the stop falls inside a block, after several whole blocks.
  for (const std::string method : {"rk4", "euler"}) {
    EXPECT_EQ(expect_same(platoon(8, method, 0.01, 100, {0.9}, {0.6, 0.65}, kDip), method + " collision"),
              StopCause::Collision);
    // 20 distinct delays behind a leader braking from 15 to 5 m/s along a table.
    std::vector<double> taus;
    for (int j = 0; j < 20; ++j) taus.push_back(0.3 + 0.015 * j);
    EXPECT_EQ(expect_same(
                  platoon(20, method, 0.01, 100, {0.68}, taus,
                          "[leader]\nprofile = \"table\"\nfile = \"brake_15_to_5.csv\"\n", "start = \"equilibrium\"\n"),
                  method + " braking"),
              StopCause::Collision);
    // u^m undefined for a negative speed (m = 1.5): the followers overshoot a leader
    // that nearly stops at t = 8 s, in the second block.
    std::string neg = platoon(2, method, 0.01, 60, {1.0}, {0.8},
                              "[leader]\nspeed = 10\nprofile = \"dip\"\ndepth = 9.9\nduration = 2\ntime = 8\n");
    neg.replace(0, 5, "m = 1.5");
    EXPECT_EQ(expect_same(neg, method + " negative speed"), StopCause::NegativeSpeed);
  }
}

TEST(Wavefront, RunsSharingTheirGridReuseItsSpansAndLeaderExactly) {
  // The second and third runs share the first's times, delays and leader, so
  // their blocks come from the thread's memo; the third also collides (the
  // replay from t = 0 then reads the memo too). Each must still equal the
  // row-by-row engine bit for bit.
  for (const std::string method : {"rk4", "euler"}) {
    const std::vector<double> taus = {0.3, 0.4488, 0.5};
    expect_same(platoon(6, method, 0.01, 30, {0.2, 0.25}, taus, kSine), method + " memo: first");
    expect_same(platoon(6, method, 0.01, 30, {0.3, 0.15}, taus, kSine), method + " memo: other gains");
    EXPECT_EQ(expect_same(platoon(6, method, 0.01, 30, {1.9}, taus, kSine), method + " memo: collides"),
              StopCause::Collision);
  }
}

TEST(Wavefront, JumpsInTheLeadersSpeedGetTheirSecondRow) {
  // Where follower 1 sees the leader's speed jump, the row-by-row stepper adds
  // a row of right limits; the wavefront ends its block there and adds the
  // same row to the tails. A step profile, the paper's default (a cruise start
  // whose leader starts from rest: a jump at t = 0), and a lagged follower 1.
  const std::string step = "[leader]\nspeed = 10\nprofile = \"step\"\ninitial_speed = 9\ntime = 2.5\n";
  const std::string paper = "[leader]\nspeed = 10\nprofile = \"exponential\"\nrate = 10\n";
  expect_same(platoon(5, "rk4", 0.01, 30, {0.3, 0.5}, {0.4, 0.3}, step), "step leader");
  expect_same(platoon(4, "rk4", 0.01, 30, {0.5, 0.6, 0.7, 0.8}, {0.5, 0.4, 0.4487989505128276, 0.3}, paper,
                      "start = \"cruise\"\n"),
              "paper's default");
  expect_same(platoon(4, "rk4", 0.01, 30, {0.3, 0.5}, {0.4, 0.3}, step, "", {0.1, 0.0}), "step leader, lagged");
  const Scenario d = default_scenario();
  EXPECT_TRUE(wavefront_applies(d));
}

TEST(Wavefront, AutoPicksItOnlyWhereItApplies) {
  Scenario s = parse_scenario(platoon(3, "rk4", 0.01, 5, {0.2}, {0.3}, kDip), "<t>");
  EXPECT_TRUE(wavefront_applies(s));
  s.simulation.method = Method::Adaptive;
  EXPECT_FALSE(wavefront_applies(s));
  // Tau = 0 (no delay) reads the stage states of the vehicle ahead: row by row.
  Scenario zero = parse_scenario(platoon(3, "rk4", 0.01, 5, {0.2}, {0.3, 0.0}, kDip), "<t>");
  EXPECT_FALSE(wavefront_applies(zero));
  // An observer that does not take blocks gets the row-by-row engine.
  test::Trace trace(4);
  EXPECT_THROW(simulate(s, trace, nullptr, Engine::Wavefront), std::invalid_argument);
}

TEST(Wavefront, ACancelledRunStopsBeforeItsFirstBlock) {
  const Scenario s = parse_scenario(platoon(3, "rk4", 0.01, 5, {0.2}, {0.3}, kDip), "<t>");
  std::atomic<bool> cancel{true};
  NullObserver none;
  const SimulationResult r = simulate(s, none, &cancel, Engine::Wavefront);
  EXPECT_EQ(r.stop.cause, StopCause::Interrupted);
  EXPECT_EQ(r.steps, 0u);
}

namespace {
// The threads the vehicles' rows came from: two show that the pipeline ran
// (the rear half always runs on its own thread, whatever the timing).
struct Threads : BlockObserver {
  std::mutex mutex;
  std::set<std::thread::id> ids;
  void step(const StepData&) override {}
  bool takes_two_open_blocks() const override { return true; }
  void vehicle_block(const VehicleBlock&) override {
    std::lock_guard<std::mutex> lock(mutex);
    ids.insert(std::this_thread::get_id());
  }
};

// simulate on two threads (the pipeline) against one: results, metrics and the
// sampled trajectory (what ccfm simulate --threads 2 writes) equal bit for bit.
StopCause expect_pipeline_same(const std::string& toml, const std::string& what) {
  SCOPED_TRACE(what);
  const Scenario s = parse_scenario(toml, what, {}, CCFM_TEST_DATA_DIR);
  MetricsObserver m1(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
  MetricsObserver m2(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
  TrajectoryRecorder r1(0.37), r2(0.37);  // sample times inside steps: the interpolated ends
  ObserverList alone({&m1, &r1});
  const SimulationResult one = simulate(s, alone, nullptr, Engine::Auto, 1);
  Threads threads;
  ObserverList both({&m2, &r2, &threads});
  const SimulationResult two = simulate(s, both, nullptr, Engine::Auto, 2);
  EXPECT_EQ(r1.time, r2.time);
  EXPECT_EQ(r1.position, r2.position);
  EXPECT_EQ(r1.speed, r2.speed);
  EXPECT_EQ(r1.acceleration, r2.acceleration);
  EXPECT_GE(r1.time.size(), 3u);
  EXPECT_EQ(threads.ids.size(), 2u);
  EXPECT_EQ(one.stop.cause, two.stop.cause);
  EXPECT_EQ(one.stop.message, two.stop.message);
  EXPECT_EQ(one.steps, two.steps);
  EXPECT_EQ(one.final_time, two.final_time);
  EXPECT_EQ(one.final_position, two.final_position);
  EXPECT_EQ(one.final_speed, two.final_speed);
  EXPECT_EQ(one.history_rows, two.history_rows);
  EXPECT_EQ(m1.result().final_time, m2.result().final_time);
  EXPECT_EQ(m1.result().platoon_settling_time, m2.result().platoon_settling_time);
  for (std::size_t i = 0; i < s.platoon.size(); ++i) {
    const VehicleMetrics &p = m1.result().vehicles[i], &q = m2.result().vehicles[i];
    EXPECT_EQ(p.peak_relative_speed, q.peak_relative_speed) << i;
    EXPECT_EQ(p.min_headway, q.min_headway) << i;
    EXPECT_EQ(p.settling_time, q.settling_time) << i;
    EXPECT_EQ(p.window_amplitude, q.window_amplitude) << i;
    EXPECT_EQ(p.final_headway, q.final_headway) << i;
  }
  return two.stop.cause;
}
}  // namespace

TEST(Wavefront, TwoThreadsGiveTheOneThreadRunBitForBit) {
  // 600 vehicles (the pipeline splits them 300 / 301), over several blocks.
  for (const std::string method : {"rk4", "euler"}) {
    expect_pipeline_same(platoon(600, method, 0.01, 20, {0.15, 0.2, 0.25}, {0.3, 0.4, 0.5}, kSine), method);
    expect_pipeline_same(platoon(600, method, 0.01, 12, {0.2, 0.3}, {0.3, 0.45}, kDip, "", {0.1, 0.0, 0.2}),
                         method + " lags");
    // A collision in the rear half, several blocks in: the run goes on from the last committed block on one thread.
    std::vector<double> alphas(600, 0.2);
    alphas[450] = 4.0;  // alpha tau = 2 > pi / 2: its oscillation grows until a headway closes
    EXPECT_EQ(expect_pipeline_same(platoon(600, method, 0.01, 40, alphas, {0.5}, kSine,
                                           "perturbation = { vehicle = 451, speed = -2.0 }\n"),
                                   method + " collision"),
              StopCause::Collision);
  }
  const std::string step = "[leader]\nspeed = 10\nprofile = \"step\"\ninitial_speed = 9\ntime = 6.5\n";
  expect_pipeline_same(platoon(600, "rk4", 0.01, 12, {0.3, 0.5}, {0.4, 0.3}, step), "rk4 step leader");
}

namespace {
// Asks the run to stop once its first block is committed (by the pipeline's rear thread).
struct CancelAtFirstCommit : BlockObserver {
  explicit CancelAtFirstCommit(std::atomic<bool>& c) : cancel(c) {}
  std::atomic<bool>& cancel;
  void step(const StepData&) override {}
  bool takes_two_open_blocks() const override { return true; }
  void commit_block() override { cancel = true; }
};
}  // namespace

// An interrupted pipeline lets its rear half catch up with the front before it
// stops: the run ends on a whole block, with every vehicle's final state at the
// final time, the state a run of exactly that duration ends in (bit for bit).
TEST(Wavefront, AnInterruptedPipelineEndsWithTheWholePlatoonAtItsFinalTime) {
  for (const std::string method : {"euler", "rk4"}) {
    SCOPED_TRACE(method);
    Scenario s = parse_scenario(platoon(600, method, 0.01, 40, {0.15, 0.2}, {0.3, 0.4}, kSine), "<t>");
    std::atomic<bool> cancel{false};
    CancelAtFirstCommit obs(cancel);
    const SimulationResult cut = simulate(s, obs, &cancel, Engine::Auto, 2);
    EXPECT_EQ(cut.stop.cause, StopCause::Interrupted);
    EXPECT_EQ(cut.stop.time, cut.final_time);
    ASSERT_GT(cut.final_time, 0.0);
    ASSERT_LT(cut.final_time, s.simulation.duration);
    s.simulation.duration = cut.final_time;
    NullObserver none;
    const SimulationResult whole = simulate(s, none, nullptr, Engine::RowByRow);
    EXPECT_EQ(whole.stop.cause, StopCause::Completed);
    EXPECT_EQ(cut.steps, whole.steps);
    EXPECT_EQ(cut.final_position, whole.final_position);
    EXPECT_EQ(cut.final_speed, whole.final_speed);
  }
}

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// trajectory.csv written behind the stepping (the CLI's one-thread runs) against
// one written inline: the same bytes, on `threads` engine threads.
StopCause expect_csv_behind_same(const std::string& toml, const std::string& what, unsigned threads) {
  SCOPED_TRACE(what);
  const Scenario s = parse_scenario(toml, what, {}, CCFM_TEST_DATA_DIR);
  const auto dir = std::filesystem::temp_directory_path() / "ccfm_csv_behind_test";
  std::filesystem::create_directories(dir);
  StopCause cause{};
  for (const bool behind : {false, true}) {
    TrajectoryCsvWriter csv(dir / (behind ? "behind.csv" : "inline.csv"), 0.37, behind);
    cause = simulate(s, csv, nullptr, Engine::Auto, threads).stop.cause;
    if (behind) csv.start_flush();  // as the CLI does: the last rows and the sync on the writer's thread
    csv.commit();
  }
  const std::string a = slurp(dir / "inline.csv"), b = slurp(dir / "behind.csv");
  EXPECT_GT(std::count(a.begin(), a.end(), '\n'), 3 * 600);  // several samples of every vehicle
  EXPECT_TRUE(a == b) << a.size() << " vs " << b.size() << " bytes";
  std::filesystem::remove_all(dir);
  return cause;
}
}  // namespace

TEST(Wavefront, CsvWrittenBehindTheSteppingIsTheSameFile) {
  for (const std::string method : {"rk4", "euler"})
    for (const unsigned threads : {1u, 2u}) {
      const std::string what = method + " on " + std::to_string(threads) + " thread(s)";
      // 40 s: four blocks, and the samples of three wait for the writer's thread.
      expect_csv_behind_same(platoon(600, method, 0.01, 40, {0.15, 0.2, 0.25}, {0.3, 0.4, 0.5}, kSine), what, threads);
      std::vector<double> alphas(600, 0.2);
      alphas[450] = 4.0;  // a collision several blocks in: the block it breaks in is shown again, shortened
      EXPECT_EQ(expect_csv_behind_same(platoon(600, method, 0.01, 40, alphas, {0.5}, kSine,
                                               "perturbation = { vehicle = 451, speed = -2.0 }\n"),
                                       what + ", collision", threads),
                StopCause::Collision);
    }
  // The row-by-row engine (adaptive steps) passes its samples to step() itself.
  expect_csv_behind_same(platoon(600, "adaptive", 0.05, 3, {0.2}, {0.4}, kSine), "adaptive", 1);
}

namespace {
// Counts its samples (every 0.5 s) on the thread behind the stepping, and fails
// at sample `fail_at`, as a full disk would, unless it is 0.
struct CountingBehind : SampledObserver {
  explicit CountingBehind(int fails_at = 0) : SampledObserver(0.5), fail_at(fails_at) { emit_behind(); }
  ~CountingBehind() override { stop_behind(); }
  void start(const StepData&) override {}
  void step(const StepData& s) override {
    thread = std::this_thread::get_id();
    clock_.step(s, [this](const StepData&, double) {
      if (++samples == fail_at) throw InputError("disk full");
    });
  }
  using SampledObserver::then_behind;
  using SampledObserver::wait_behind;
  int fail_at, samples = 0;
  std::thread::id thread;
};
}  // namespace

TEST(Wavefront, ATaskQueuedBehindRunsAfterEverySampleOnTheWritersThread) {
  CountingBehind counting;
  const Scenario s = parse_scenario(platoon(600, "euler", 0.01, 40, {0.2}, {0.4}, kSine), "queued task");
  simulate(s, counting, nullptr, Engine::Auto, 1);
  int seen = -1;
  std::thread::id thread;
  counting.then_behind([&] {
    seen = counting.samples;
    thread = std::this_thread::get_id();
    throw InputError("sync failed");
  });
  EXPECT_THROW(counting.wait_behind(), InputError);
  // Every sample of [0, 40] s every 0.5 s (start() does not emit t = 0 here, step() does), none left to come.
  EXPECT_EQ(seen, 81);
  EXPECT_EQ(counting.samples, 81);
  EXPECT_NE(thread, std::this_thread::get_id());
}

TEST(Wavefront, WhatTheWriterThreadThrowsReachesTheCaller) {
  // A writer whose fifth sample fails (as a full disk would): waiting for it reports it.
  CountingBehind failing(5);
  const Scenario s = parse_scenario(platoon(600, "rk4", 0.01, 40, {0.2}, {0.4}, kSine), "failing writer");
  simulate(s, failing, nullptr, Engine::Auto, 1);
  EXPECT_THROW(failing.wait_behind(), InputError);
  EXPECT_EQ(failing.samples, 5);  // nothing after the failure
  EXPECT_NE(failing.thread, std::this_thread::get_id());
}
