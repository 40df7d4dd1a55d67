#pragma once
// Private to the simulator: the model's parameters laid out for the hot loops,
// the initial state, and the checks that stop a run.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <variant>
#include <vector>

#include "ccfm/model/laws/ghr_kernel.hpp"
#include "ccfm/sim/history.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm::detail {

/// GHR's acceleration of follower i, its powers fixed at compile time (with_power).
/// `vehicle(i)` is follower i's alone, with its gain in a register (the loops of
/// the wavefront engine call that).
template <class PM, class PL>
struct GhrAccel {
  const double* gain;  // kappa alpha_i, index 0 unused
  PM m;
  PL l;
  struct Vehicle {
    double gain;
    PM m;
    PL l;
    double operator()(double u_self, double u_lead, double x_self, double x_lead) const {
      return ccfm_acceleration(gain, m, l, u_self, u_lead, x_self, x_lead);
    }
  };
  Vehicle vehicle(std::size_t i) const { return {gain[i], m, l}; }
  double operator()(std::size_t i, double u_self, double u_lead, double x_self, double x_lead) const {
    return vehicle(i)(u_self, u_lead, x_self, x_lead);
  }
  // GHR reads no undelayed speed.
  double operator()(std::size_t i, double u_self, double u_lead, double x_self, double x_lead, double) const {
    return vehicle(i)(u_self, u_lead, x_self, x_lead);
  }
};

/// Another law's acceleration of follower i, scaled by kappa, through the
/// law's kernel (law.hpp), one per follower. The five-argument call takes
/// v_now to be u_self: right where every input is at the same time (tau = 0,
/// or a law that reads no v_now); the six-argument one takes the own speed
/// at the stage's time (SimContext::reads_v_now).
template <class K>
struct LawAccel {
  const K* kernels;  // follower i's at [i - 1]
  double kappa;
  static double at(const K& k, double kappa, double u_self, double u_lead, double x_self, double x_lead, double u_now) {
    return kappa * k(LawInputs<double>{x_lead - x_self, u_self, u_lead - u_self, u_now});
  }
  static double at(const K& k, double kappa, double u_self, double u_lead, double x_self, double x_lead) {
    return at(k, kappa, u_self, u_lead, x_self, x_lead, u_self);
  }
  double operator()(std::size_t i, double u_self, double u_lead, double x_self, double x_lead, double u_now) const {
    return at(kernels[i - 1], kappa, u_self, u_lead, x_self, x_lead, u_now);
  }
  struct Vehicle {
    K k;
    double kappa;
    double operator()(double u_self, double u_lead, double x_self, double x_lead) const {
      return at(k, kappa, u_self, u_lead, x_self, x_lead);
    }
    static constexpr bool kBlocks = true;  // the wavefront's chunks in whole vectors (wavefront/evaluate.hpp)
    /// A kernel that evaluates many points at once (a custom law's): the
    /// wavefront's chunk, out[j SO] from (us[j], ul[j SL], xs[j], xl[j SL]), as at().
    static constexpr bool kMany = requires(const K& kernel, const double* p, double* o) {
      kernel.many(1, p, p, p, p, o);
    };
    template <std::size_t SO, std::size_t SL>
    void many(std::size_t n, double* out, const double* us, const double* ul, const double* xs,
              const double* xl) const {
      constexpr std::size_t B = 64;
      double s[B], dv[B], a[B];
      for (std::size_t j0 = 0; j0 < n; j0 += B) {
        const std::size_t m = std::min(B, n - j0);
        for (std::size_t j = 0; j < m; ++j) {
          s[j] = xl[(j0 + j) * SL] - xs[j0 + j];
          dv[j] = ul[(j0 + j) * SL] - us[j0 + j];
        }
        k.many(m, s, us + j0, dv, us + j0, a);
        for (std::size_t j = 0; j < m; ++j) out[(j0 + j) * SO] = kappa * a[j];
      }
    }
  };
  Vehicle vehicle(std::size_t i) const { return {kernels[i - 1], kappa}; }
  double operator()(std::size_t i, double u_self, double u_lead, double x_self, double x_lead) const {
    return at(kernels[i - 1], kappa, u_self, u_lead, x_self, x_lead);
  }
};

/// Each follower's kernel of the platoon's law, one vector per law of OtherLaw.
template <class V>
struct KernelsOf;
template <class... F>
struct KernelsOf<std::variant<F...>> {
  using type = std::variant<std::vector<LawKernel<typename F::law_type>>...>;
};
using LawKernels = KernelsOf<OtherLaw>::type;

struct SimContext {
  const SimulationSettings& settings;
  const LeaderProfile& leader;
  std::size_t n;                // followers; arrays below have n + 1 entries, [0] = leader
  std::vector<double> gain;     // kappa * alpha_i
  std::vector<double> tau;      // s
  std::vector<double> headway;  // m, the equilibrium spacings (the adaptive method's position scale)
  std::vector<double> lag;      // s, actuator lags (0: the command acts at once)
  bool any_lag = false;
  std::vector<int> group;                        // index into `taus` for tau_i > 0, -1 for tau_i = 0
  std::vector<double> taus;                      // distinct positive delays
  double tau_max = 0.0, tau_min_positive = 0.0;  // 0 when there is none
  Power m, l;
  bool m_integer;
  const OtherLaw* law = nullptr;  // null: GHR (gain, m, l); else the platoon's law
  LawKernels kernels;             // with `law`: each follower's kernel of it
  bool reads_v_now = false;       // the law reads the own speed at t (a custom law's v_now)
  bool ring = false;              // a ring road: column 0 is car n's image one lap ahead (x_n + L)
  double ring_length = 0.0;       // m
  double kappa = 1.0;
  std::vector<double> x_init, u_init;  // state at t = 0; history before is x_init + u_init t
  std::vector<double> a_init;          // lagged followers' acceleration at t = 0 (0 unless perturbed)
  double leader_history_speed = 0.0;   // the leader's speed before t = 0 (u_init[0])
  const std::atomic<bool>* cancel;

  SimContext(const SimulationCase& s, const std::atomic<bool>* cancel);
  /// Calls f with the law's acceleration functor, dispatched once (at compile
  /// time inside f): GhrAccel with GHR's powers, or LawAccel of the platoon's law.
  template <class F>
  decltype(auto) with_law(F&& f) const {
    if (!law)
      return with_power(m, [&](auto pm) {
        return with_power(l, [&](auto pl) { return f(GhrAccel<decltype(pm), decltype(pl)>{gain.data(), pm, pl}); });
      });
    return std::visit(
        [&](const auto& ks) {
          return f(LawAccel<typename std::decay_t<decltype(ks)>::value_type>{ks.data(), kappa});
        },
        kernels);
  }
  /// One follower's acceleration, outside the hot loops (the initial history).
  double accel(std::size_t i, double u_self, double u_lead, double x_self, double x_lead) const {
    return with_law([&](const auto& acc) { return acc(i, u_self, u_lead, x_self, x_lead); });
  }

  /// The first breakdown in a new row (collision, undefined power, non-finite),
  /// with the collision time interpolated between t0 and t1.
  StopEvent check(double t0, const double* x0, double t1, const double* x1, const double* u1, const double* a1) const;
  // The leader: its profile from t = 0, steady at leader_history_speed before.
  double lead_x(double t) const { return t < 0 ? leader_history_speed * t : leader.position(t); }
  double lead_u(double t) const { return t < 0 ? leader_history_speed : leader.speed(t); }
  double lead_a(double t) const { return t < 0 ? 0.0 : leader.acceleration(t); }
  // The leader's speed as seen from a step that ends (before) or starts (after)
  // at t: at a jump the two differ, and a delayed time within rounding of a
  // jump is taken to be on it, so that a step landed on the jump's image
  // t_jump + tau sees one side only.
  double lead_u_before(double t) const {
    const double* j = jump_near(t);
    return !j ? lead_u(t) : *j <= 0 ? leader_history_speed : leader.speed_before(*j);
  }
  double lead_u_after(double t) const {
    const double* j = jump_near(t);
    return j ? leader.speed(*j) : lead_u(t);
  }
  const double* jump_near(double t) const {
    for (const double& j : speed_jumps)
      if (std::abs(t - j) <= 1e-11 * std::max(1.0, std::abs(j))) return &j;
    return nullptr;
  }
  std::vector<double> speed_jumps;  // where the leader's speed jumps, t = 0 included when it does there
  bool cancelled() const { return cancel && cancel->load(std::memory_order_relaxed); }
};

/// The rk4 and adaptive steppers' first rows (the linear history before t = 0,
/// and both limits at t = 0); `cmd` gets lagged followers' initial commands.
void push_initial_history(const SimContext& c, double h, History& hist, std::vector<double>& cmd);

/// On a ring, column 0 of a row mirrors car n one lap ahead.
inline void mirror_ring_image(const SimContext& c, double* x, double* u, double* a) {
  x[0] = x[c.n] + c.ring_length;
  u[0] = u[c.n];
  a[0] = a[c.n];
}

SimulationResult run_euler(const SimContext& c, Observer& obs);
SimulationResult run_rk4(const SimContext& c, Observer& obs);
SimulationResult run_adaptive(const SimContext& c, Observer& obs);
/// The wavefront engine (wavefront/): euler, or rk4 with every tau > 0.
bool wavefront_applies(const SimContext& c);
SimulationResult run_wavefront(const SimContext& c, BlockObserver& obs);
/// The same on two threads, the platoon's front and rear halves one block apart.
SimulationResult run_pipelined(const SimContext& c, BlockObserver& obs);
/// A ring's rk4 and adaptive runs (stepper_ring.cpp): stage by stage over all cars.
SimulationResult run_ring_rk4(const SimContext& c, Observer& obs);
SimulationResult run_ring_adaptive(const SimContext& c, Observer& obs);

}  // namespace ccfm::detail
