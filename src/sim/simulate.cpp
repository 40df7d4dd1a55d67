#include "ccfm/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "ccfm/core/error.hpp"
#include "ccfm/core/hermite.hpp"
#include "sim/sim_internal.hpp"

namespace ccfm {

std::string to_string(StopCause c) {
  switch (c) {
    case StopCause::Completed: return "completed";
    case StopCause::Collision: return "collision";
    case StopCause::NegativeSpeed: return "negative_speed";
    case StopCause::NonFinite: return "non_finite";
    case StopCause::Interrupted: return "interrupted";
  }
  return "?";
}

StepData::Point StepData::at(std::size_t i, double t) const {
  if (i == 0 && leader && t >= 0) return {leader->position(t), leader->speed(t), leader->acceleration(t)};
  const double dt = t1 - t0;
  if (dt <= 0) return {x1[i], u1[i], a1[i]};
  const double th = std::clamp((t - t0) / dt, 0.0, 1.0);
  const HermiteWeights w = hermite_weights(th, dt);
  return {w(x0[i], u0[i], x1[i], u1[i]), w(u0[i], a0[i], u1[i], a1[i]), (1 - th) * a0[i] + th * a1[i]};
}

double start_speed(Start start, const LeaderProfile& leader) {
  switch (start) {
    case Start::Equilibrium: return leader.initial_speed();
    case Start::Cruise: return leader.final_speed();
    case Start::Rest: return 0.0;
  }
  return 0.0;
}

namespace {
double start_speed(const SimulationCase& s) { return start_speed(s.simulation.start, s.leader); }

std::string describe_vehicle_time(double t, std::size_t i) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "t = %.6g s, vehicle %zu: ", t, i);
  return buf;
}
}  // namespace

void validate_simulation(const SimulationCase& s) {
  const SimulationSettings& sim = s.simulation;
  const Platoon& p = s.platoon;
  if (sim.step > sim.duration)
    throw ValidationError("simulation.step", format_number(sim.step),
                          "must be <= simulation.duration = " + format_number(sim.duration) + " s");
  // Grid points are k * step with k counted exactly: beyond 2^53 steps k no longer
  // is (and beyond 2^64 the counter wrapped to 0, faking a completed run).
  if (const double steps = std::ceil(sim.duration / sim.step); !(steps <= 0x1p53))
    throw ValidationError("simulation.step", format_number(sim.step),
                          "gives " + format_number(steps) + " steps for simulation.duration = " +
                              format_number(sim.duration) + " s, more than a step counter holds exactly (2^53); " +
                              "use a step >= " + format_number(sim.duration / 0x1p53) + " s");
  if (sim.method == Method::Euler) {
    // The paper's scheme has no partial last step: the run must end at the duration.
    const double steps = sim.duration / sim.step;
    if (std::abs(steps - std::round(steps)) > 1e-9 * std::max(1.0, steps))
      throw ValidationError("simulation.step", format_number(sim.step),
                            "must divide simulation.duration = " + format_number(sim.duration) +
                                " s for method \"euler\" (it has no partial step; " + format_number(steps) +
                                " steps would not end at the duration)");
  }
  if (sim.method == Method::Rk4) {
    // The delayed states of a step must already be stored: step <= every positive tau.
    for (std::size_t i = 1; i <= p.size(); ++i) {
      const double tau = p.follower(i).tau;
      if (tau > 0 && sim.step > tau)
        throw ValidationError("simulation.step", format_number(sim.step),
                              "must be <= the smallest positive delay (vehicle " + std::to_string(i) +
                                  "'s tau = " + format_number(tau) +
                                  " s) for method \"rk4\"; use a smaller step, or method "
                                  "\"adaptive\" or \"euler\"");
    }
  }
  // The lag state decays at rate 1/T: an explicit step beyond the method's
  // stability interval on the real axis (Euler 2, RK4 2.785) would make it grow.
  if (sim.method != Method::Adaptive) {
    const double factor = sim.method == Method::Euler ? 2.0 : 2.5;
    for (std::size_t i = 1; i <= p.size(); ++i) {
      const double T = p.follower(i).actuator_lag;
      if (T > 0 && !(sim.step < factor * T))
        throw ValidationError("simulation.step", format_number(sim.step),
                              "must be < " + format_number(factor) + " x vehicle " + std::to_string(i) +
                                  "'s actuator_lag = " + format_number(T) + " s for method \"" + to_string(sim.method) +
                                  "\" (the explicit update of the lag is unstable beyond); use a smaller step or "
                                  "method \"adaptive\"");
    }
  }
  // Sampled at most once per step: a finer sampling only repeats the dense output, and a
  // vanishing one never ends.
  if (sim.sample_every < sim.step)
    throw ValidationError("simulation.sample_every", format_number(sim.sample_every),
                          "must be >= simulation.step = " + format_number(sim.step) + " s");
  if (sim.sample_every > sim.duration)
    throw ValidationError(
        "simulation.sample_every", format_number(sim.sample_every),
        "must be <= simulation.duration = " + format_number(sim.duration) + " s (otherwise only t = 0 is sampled)");
  const double u = start_speed(s);
  if (sim.perturbation) {
    const double up = u + sim.perturbation->speed;
    if (up < 0 && std::floor(p.m()) != p.m())
      throw ValidationError("simulation.perturbation.speed", format_number(sim.perturbation->speed),
                            "would make vehicle " + std::to_string(sim.perturbation->vehicle) +
                                "'s initial speed negative, where u^m is undefined for m = " + format_number(p.m()));
    if (sim.perturbation->acceleration != 0.0 && p.follower(sim.perturbation->vehicle).actuator_lag == 0.0)
      throw ValidationError("simulation.perturbation.acceleration", format_number(sim.perturbation->acceleration),
                            "applies only to a follower with an actuator lag (vehicle " +
                                std::to_string(sim.perturbation->vehicle) +
                                " has actuator_lag = 0: its acceleration is the law's command, not a state)");
    if (p.follower(sim.perturbation->vehicle).headway + sim.perturbation->headway <= 0)
      throw ValidationError("simulation.perturbation.headway", format_number(sim.perturbation->headway),
                            "must keep the initial headway > 0 (it is added to headway " +
                                format_number(p.follower(sim.perturbation->vehicle).headway) + " m)");
    // On a ring the kick moves one car back: the car behind it (car 1 behind car N) loses that spacing.
    const std::size_t next = sim.perturbation->vehicle % p.size() + 1;
    if (s.road.ring() && p.size() > 1 && !(p.follower(next).headway - sim.perturbation->headway > 0))
      throw ValidationError("simulation.perturbation.headway", format_number(sim.perturbation->headway),
                            "must be < car " + std::to_string(next) + "'s spacing " +
                                format_number(p.follower(next).headway) + " m: on a ring the kick moves car " +
                                std::to_string(sim.perturbation->vehicle) +
                                " back, and the car behind it loses that spacing");
  }
}

std::vector<std::string> plausibility_warnings(const SimulationCase& s) {
  // Human drivers react in about 0.5-2.5 s, automated ones faster; no road speed is near 70 m/s.
  constexpr double kTauPlausible = 5.0, kSpeedPlausible = 70.0;
  std::vector<std::string> w;
  std::size_t slow = 0, first = 0;
  for (std::size_t i = 1; i <= s.platoon.size(); ++i)
    if (s.platoon.follower(i).tau > kTauPlausible) {
      if (!slow) first = i;
      ++slow;
    }
  if (slow)
    w.push_back("vehicle " + std::to_string(first) + "'s tau = " + format_number(s.platoon.follower(first).tau) + " s" +
                (slow > 1 ? " (and " + std::to_string(slow - 1) + " more)" : "") + " is above " +
                format_number(kTauPlausible) +
                " s, far beyond drivers' reaction times (about 0.5-2.5 s): milliseconds typed as seconds?");
  const double top = s.leader.speed_range().second;
  if (top > kSpeedPlausible)
    w.push_back("the leader's speed reaches " + format_number(top) + " m/s (" + format_brief(top * 3.6) +
                " km/h), above " + format_number(kSpeedPlausible) + " m/s: km/h typed as m/s?");
  return w;
}

std::vector<std::string> simulation_warnings(const SimulationCase& s) {
  std::vector<std::string> w = plausibility_warnings(s);
  const SimulationSettings& sim = s.simulation;
  if (sim.window > sim.duration)
    w.push_back("simulation.window = " + format_number(sim.window) + " s is longer than simulation.duration = " +
                format_number(sim.duration) + " s: the window amplitude covers the whole run");
  if (sim.method == Method::Euler)
    for (std::size_t i = 1; i <= s.platoon.size(); ++i) {
      const double tau = s.platoon.follower(i).tau;
      if (tau > 0 && sim.step > tau) {
        w.push_back("simulation.step = " + format_number(sim.step) + " s is longer than vehicle " + std::to_string(i) +
                    "'s tau = " + format_number(tau) + " s: the Euler scheme rounds that delay to " +
                    format_number(std::round(tau / sim.step) * sim.step) + " s");
        break;
      }
    }
  // Accepted up to the stability limit, but a lag spanning few steps is resolved
  // poorly: RK4's error on it grows like (step / T)^4 (an m = 0 limit cycle's
  // amplitude was 17x off at step = 2 T, 12% at T / 2, under 2% at T / 4).
  if (sim.method != Method::Adaptive)
    for (std::size_t i = 1; i <= s.platoon.size(); ++i) {
      const double T = s.platoon.follower(i).actuator_lag;
      if (T > 0 && sim.step > T / 4) {
        w.push_back("simulation.step = " + format_number(sim.step) + " s is more than a quarter of vehicle " +
                    std::to_string(i) + "'s actuator_lag = " + format_number(T) +
                    " s: the lag is resolved by few steps, and slow effects (growth rates near kappa_cr) may be "
                    "inaccurate; use step <= " +
                    format_number(T / 4) + " s or method \"adaptive\"");
        break;
      }
    }
  const double u = start_speed(s);
  if (s.platoon.m() > 0) {
    for (std::size_t i = 1; i <= s.platoon.size(); ++i) {
      const bool perturbed = s.simulation.perturbation && s.simulation.perturbation->vehicle == i;
      const double ui = u + (perturbed ? s.simulation.perturbation->speed : 0.0);
      if (ui == 0.0) {
        w.push_back("followers start at zero speed (start = \"" + to_string(s.simulation.start) +
                    "\", leader's initial "
                    "speed " +
                    format_number(s.leader.initial_speed()) + " m/s) and m = " + format_number(s.platoon.m()) +
                    " > 0: a follower at zero speed never accelerates (the u^m factor), so vehicle " +
                    std::to_string(i) + " and those behind it may never move; consider start = \"cruise\"");
        break;
      }
    }
  }
  return w;
}

namespace {
// The ring's uniform flow: car 1 at 0, each car its spacing behind the one
// ahead, index 0 car N's image one lap ahead. A position kick moves one car
// only: its spacing grows by it and the next car's shrinks by it.
InitialState ring_initial_state(const SimulationCase& s) {
  const std::size_t n = s.platoon.size();
  const double L = s.road.length;
  InitialState st;
  st.position.assign(n + 1, 0.0);
  st.speed.assign(n + 1, s.road.speed);
  st.acceleration.assign(n + 1, 0.0);
  for (std::size_t i = 2; i <= n; ++i) st.position[i] = st.position[i - 1] - s.platoon.follower(i).headway;
  if (const auto& p = s.simulation.perturbation) {
    st.position[p->vehicle] -= p->headway;
    st.speed[p->vehicle] += p->speed;
    st.acceleration[p->vehicle] = p->acceleration;
  }
  st.position[0] = st.position[n] + L;
  st.speed[0] = st.speed[n];
  st.acceleration[0] = st.acceleration[n];
  for (std::size_t i = 1; i <= n; ++i) st.headway.push_back(st.position[i - 1] - st.position[i]);
  return st;
}
}  // namespace

InitialState initial_state(const SimulationCase& s) {
  if (s.road.ring()) return ring_initial_state(s);
  const std::size_t n = s.platoon.size();
  const double u0 = start_speed(s);
  InitialState st;
  st.position.assign(n + 1, 0.0);
  st.speed.assign(n + 1, u0);
  st.acceleration.assign(n + 1, 0.0);
  // "cruise" and "rest" put the whole platoon, leader included, in that state
  // before t = 0; "equilibrium" moves everyone at the leader's initial speed.
  for (std::size_t i = 1; i <= n; ++i) {
    double b = s.platoon.follower(i).headway;
    if (s.simulation.perturbation && s.simulation.perturbation->vehicle == i) {
      b += s.simulation.perturbation->headway;
      st.speed[i] += s.simulation.perturbation->speed;
      st.acceleration[i] = s.simulation.perturbation->acceleration;
    }
    st.position[i] = st.position[i - 1] - b;
    st.headway.push_back(b);
  }
  return st;
}

namespace detail {

namespace {
// One vectorisable pass: every gap positive, every value finite, and no negative
// speed where `check_sign` (comparisons with NaN are false, so NaN fails too).
bool all_healthy(const double* __restrict x, const double* __restrict u, const double* __restrict a, std::size_t n,
                 bool check_sign) {
  constexpr double kMax = std::numeric_limits<double>::max();
  const double u_floor = check_sign ? 0.0 : -kMax;
  long bad = 0;
  for (std::size_t i = 1; i <= n; ++i) {
    const double gap = x[i - 1] - x[i];
    bad += (gap > 0 ? 0 : 1) + (std::abs(x[i]) <= kMax ? 0 : 1) + (u[i] >= u_floor && u[i] <= kMax ? 0 : 1) +
           (std::abs(a[i]) <= kMax ? 0 : 1);
  }
  return bad == 0;
}
}  // namespace

SimContext::SimContext(const SimulationCase& s, const std::atomic<bool>* c)
    : settings(s.simulation), leader(s.leader), n(s.platoon.size()), m(s.platoon.m()), l(s.platoon.l()), cancel(c) {
  m_integer = std::floor(s.platoon.m()) == s.platoon.m();
  ring = s.road.ring();
  ring_length = s.road.length;
  law = s.platoon.other_law();
  kappa = s.platoon.kappa();
  if (law)
    kernels = std::visit(
        [](const auto& lf) {
          using L = std::decay_t<decltype(lf.law)>;
          std::vector<LawKernel<L>> ks;
          ks.reserve(lf.params.size());
          for (const auto& p : lf.params) ks.emplace_back(lf.law, p);
          return LawKernels{std::move(ks)};
        },
        *law);
  // v_now is the own speed at the stage's time, not delayed: the row-by-row
  // steppers evaluate such a law stage by stage (the wavefront engine, which
  // evaluates a chunk of steps ahead from delayed rows, does not take it).
  if (law)
    if (const auto* custom = std::get_if<LawFollowers<laws::Custom>>(law)) reads_v_now = custom->law.uses_v_now();
  gain.assign(n + 1, 0.0);
  tau.assign(n + 1, 0.0);
  headway.assign(n + 1, 0.0);
  lag.assign(n + 1, 0.0);
  group.assign(n + 1, -1);
  for (std::size_t i = 1; i <= n; ++i) {
    const Vehicle& v = s.platoon.follower(i);
    gain[i] = s.platoon.kappa() * v.alpha;
    tau[i] = v.tau;
    headway[i] = v.headway;
    lag[i] = v.actuator_lag;
    any_lag = any_lag || v.actuator_lag > 0;
    if (v.tau > 0) {
      auto it = std::find(taus.begin(), taus.end(), v.tau);
      group[i] = static_cast<int>(it - taus.begin());
      if (it == taus.end()) taus.push_back(v.tau);
    }
  }
  if (!taus.empty()) {
    tau_max = *std::max_element(taus.begin(), taus.end());
    tau_min_positive = *std::min_element(taus.begin(), taus.end());
  }
  InitialState init = initial_state(s);
  x_init = std::move(init.position);
  u_init = std::move(init.speed);
  a_init = std::move(init.acceleration);
  leader_history_speed = u_init[0];
  if (leader_history_speed != leader.speed(0.0)) speed_jumps.push_back(0.0);
  for (double j : leader.speed_jumps()) speed_jumps.push_back(j);
}

StopEvent SimContext::check(double t0, const double* x0, double t1, const double* x1, const double* u1,
                            const double* a1) const {
  // Fast path, one branch-free pass (comparisons with NaN are false, so a NaN
  // anywhere fails it); the detailed pass below runs only when something is off.
  const bool ok =
      all_healthy(x1, u1, a1, n, !m_integer) && std::isfinite(x1[0]) && std::isfinite(u1[0]) && std::isfinite(a1[0]);
  if (ok) return {};
  if (!std::isfinite(x1[0]) || !std::isfinite(u1[0]) || !std::isfinite(a1[0])) {
    StopEvent e;
    e.cause = StopCause::NonFinite;
    e.time = t1;
    e.message = describe_vehicle_time(t1, 0) +
                "the leader's position, speed or acceleration is no longer finite "
                "(its profile cannot be evaluated there)";
    return e;
  }
  for (std::size_t i = 1; i <= n; ++i) {
    StopEvent e;
    e.vehicle = i;
    e.time = t1;
    const double gap = x1[i - 1] - x1[i];
    if (!std::isfinite(x1[i]) || !std::isfinite(u1[i]) || !std::isfinite(a1[i])) {
      e.cause = StopCause::NonFinite;
      e.message = describe_vehicle_time(t1, i) + "position, speed or acceleration is no longer finite";
    } else if (!(gap > 0)) {
      const double g0 = x0[i - 1] - x0[i];
      e.cause = StopCause::Collision;
      e.time = g0 > 0 && t1 > t0 ? t0 + (t1 - t0) * g0 / (g0 - gap) : t1;
      e.message = describe_vehicle_time(e.time, i) + "headway reached zero (collision: the model breaks down)";
    } else if (u1[i] < 0 && !m_integer) {
      e.cause = StopCause::NegativeSpeed;
      e.message = describe_vehicle_time(t1, i) +
                  "speed became negative, where u^m is undefined for m = " + format_number(m.exponent());
    } else {
      continue;
    }
    return e;
  }
  return {};
}

}  // namespace detail

SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel) {
  return simulate(s, obs, cancel, Engine::Auto);
}

bool wavefront_applies(const SimulationCase& s) {
  validate_simulation(s);
  return detail::wavefront_applies(detail::SimContext(s, nullptr));
}

SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel, Engine engine) {
  return simulate(s, obs, cancel, engine, 1);
}

SimulationResult simulate(const SimulationCase& s, Observer& obs, const std::atomic<bool>* cancel, Engine engine,
                          unsigned threads) {
  validate_simulation(s);
  const detail::SimContext ctx(s, cancel);
  if (engine == Engine::Wavefront && ctx.ring)
    throw std::invalid_argument(
        "simulate: the wavefront engine runs open platoons only (it advances each vehicle behind the one ahead "
        "over a block of steps; on a ring car 1 follows car N within the block); use the row-by-row engine");
  BlockObserver* blocks = taking_blocks(obs);
  if (engine == Engine::Wavefront && !(detail::wavefront_applies(ctx) && blocks))
    throw std::invalid_argument(
        "simulate: the wavefront engine needs method euler or rk4 with every tau > 0, and an observer "
        "that takes blocks");
  if (engine != Engine::RowByRow && blocks && detail::wavefront_applies(ctx)) {
    // Halves of fewer than 256 vehicles would spend their block waiting on each other.
    if (threads >= 2 && blocks->takes_two_open_blocks() && ctx.n + 1 >= 512) return detail::run_pipelined(ctx, *blocks);
    return detail::run_wavefront(ctx, *blocks);
  }
  if (ctx.ring && s.simulation.method != Method::Euler)
    return s.simulation.method == Method::Rk4 ? detail::run_ring_rk4(ctx, obs) : detail::run_ring_adaptive(ctx, obs);
  switch (s.simulation.method) {
    case Method::Euler: return detail::run_euler(ctx, obs);
    case Method::Rk4: return detail::run_rk4(ctx, obs);
    case Method::Adaptive: return detail::run_adaptive(ctx, obs);
  }
  return {};
}

}  // namespace ccfm
