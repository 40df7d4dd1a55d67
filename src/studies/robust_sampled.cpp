// `robust` for any law and on a ring (robust.hpp): each draw's scenario is
// judged by the spectrum engine, as `analyze` judges it (law_analysis.hpp for
// an open road's followers one by one, ring_analysis.hpp for the ring's closed
// loop). Neither has the GHR regime thresholds in closed form, so the worst
// case is a search (the corners of the ranges and every Monte Carlo draw), and
// the sensitivities are first-order indices from the draws themselves.
#include <algorithm>
#include <cmath>
#include <limits>
#include <variant>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/linear/law_linearisation.hpp"
#include "ccfm/linear/ring_analysis.hpp"
#include "ccfm/model/road.hpp"
#include "studies/robust_internal.hpp"

namespace ccfm::detail {

namespace {
using Field = UncertainParameter::Field;
// The corners of the ranges are searched up to this many uncertain numbers (2^8 = 256 judgements).
constexpr std::size_t kMaxCornerParameters = 8;

// One draw's numbers, held as the scenario's own values and set by key.
struct SampledCase {
  std::optional<OtherLaw> law;
  std::vector<Vehicle> followers;
  double m = 0, l = 0, kappa = 1, U = 0;
  Road road;

  explicit SampledCase(const StudyCase& s)
      : followers(s.platoon.followers()),
        m(s.platoon.m()),
        l(s.platoon.l()),
        kappa(s.platoon.kappa()),
        U(s.road.ring() ? s.road.speed : s.leader.final_speed()),
        road(s.road) {
    if (const OtherLaw* o = s.platoon.other_law()) law = *o;
  }

  void set(const UncertainParameter& p, double x) {
    Vehicle* v = p.vehicle > 0 ? &followers[p.vehicle - 1] : nullptr;
    switch (p.field) {
      case Field::Alpha: v->alpha = x; break;
      case Field::Tau: v->tau = x; break;
      case Field::Headway: v->headway = x; break;
      case Field::ActuatorLag: v->actuator_lag = x; break;
      case Field::LeaderSpeed: U = x; break;
      case Field::M: m = x; break;
      case Field::L: l = x; break;
      case Field::RoadLength: road.length = x; break;
      case Field::LawKey:
        std::visit(
            [&](auto& lf) {
              for (const auto& k : lf.law.parameters())
                if (k.key == p.name) lf.params[p.vehicle - 1].*k.member = x;
            },
            *law);
        break;
    }
  }

  Platoon platoon(const std::vector<Vehicle>& vs) const {
    return law ? Platoon(*law, kappa, vs) : Platoon(m, l, kappa, vs);
  }
};

// A draw's verdicts: failures [not locally stable, oscillatory, string unstable].
struct Verdicts {
  std::array<bool, 3> platoon{false, false, false};
  std::vector<std::array<bool, 3>> vehicles;  // open roads: each follower's
  double rightmost_re = -kInf;                // 1/s: the platoon's slowest (largest) Re of a rightmost root
  std::size_t critical_vehicle = 0;           // open roads: whose it is
};

Verdicts judge(const SampledCase& c) {
  Verdicts out;
  const std::size_t N = c.followers.size();
  try {
    if (c.road.ring()) {
      // The uniform flow of the draw's ring (its spacings move with its numbers), then its loop.
      const Platoon p0 = c.platoon(c.followers);
      const RingFlow flow = ring_flow(p0, c.road.length, c.law ? std::nullopt : std::optional<double>(c.road.speed));
      std::vector<Vehicle> vs = c.followers;
      for (std::size_t i = 0; i < N; ++i) vs[i].headway = flow.spacing[i];
      Road road = c.road;
      road.speed = flow.speed;
      const RingAnalysis a = analyze_ring(c.platoon(vs), road);
      const bool real = a.omega <= kRealRootTolerance * std::max(1.0, std::abs(a.rightmost_root));
      out.platoon = {!a.locally_stable, !(a.locally_stable && real), false};
      out.rightmost_re = a.rightmost_root.real();
      return out;
    }
    const std::vector<FollowerLoop> loops = follower_loops(c.platoon(c.followers), c.U);
    out.vehicles.resize(N);
    for (std::size_t i = 0; i < N; ++i) {
      const LoopAnalysis a = analyze_loop(loops[i]);
      out.vehicles[i] = {!a.locally_stable, !a.non_oscillatory, !a.string_stable};
      for (std::size_t k = 0; k < 3; ++k) out.platoon[k] = out.platoon[k] || out.vehicles[i][k];
      if (a.rightmost_root.real() > out.rightmost_re || out.critical_vehicle == 0) {
        out.rightmost_re = a.rightmost_root.real();
        out.critical_vehicle = i + 1;
      }
    }
  } catch (const ValidationError&) {
    // No steady flow at the draw's numbers (a law without an equilibrium at U, a
    // ring without a uniform flow): nothing holds there, and it counts as failing all.
    out.platoon = {true, true, !c.road.ring()};
    out.vehicles.assign(c.road.ring() ? 0 : N, {true, true, true});
    out.rightmost_re = kInf;
  }
  return out;
}
}  // namespace

void sample_verdicts(const StudyCase& s, const RobustOptions& opt, RobustResult& r, const Progress& progress) {
  const std::size_t S = opt.samples, P = s.uncertain.size(), N = s.platoon.size();
  const bool ring = s.road.ring();
  const SampledCase nominal(s);
  r.string_judged = !ring;
  r.sensitivity_estimator = "given data (binned)";
  r.drawn.assign(S, std::vector<double>(P));
  r.fails.assign(S, {false, false, false});
  std::vector<Verdicts> verdicts(S);
  parallel_for(
      S, opt.threads,
      [&](std::size_t j) {
        if (opt.cancel && opt.cancel->load(std::memory_order_relaxed)) return;
        SampledCase c = nominal;
        for (std::size_t p = 0; p < P; ++p)
          c.set(s.uncertain[p], r.drawn[j][p] = draw(s.uncertain[p], opt.seed, j, p, 0));
        verdicts[j] = judge(c);
        r.fails[j] = verdicts[j].platoon;
      },
      progress && !opt.simulate ? progress : Progress{});

  for (int c = 0; c < 3; ++c) {
    std::size_t k = 0;
    for (const auto& f : r.fails) k += f[static_cast<std::size_t>(c)];
    r.failure[c] = wilson_interval(k, S);
  }
  if (!ring) {
    r.per_vehicle.resize(N);
    for (std::size_t i = 0; i < N; ++i)
      for (std::size_t c = 0; c < 3; ++c) {
        std::size_t k = 0;
        for (const Verdicts& v : verdicts) k += v.vehicles[i][c];
        r.per_vehicle[i][c] = wilson_interval(k, S);
      }
  }
  // Each criterion's failure indicator against each parameter's draws.
  r.sensitivity.assign(3, std::vector<SobolIndex>(P));
  for (std::size_t c = 0; c < 3; ++c) {
    if (c == 2 && ring) break;
    std::vector<double> y(S);
    for (std::size_t j = 0; j < S; ++j) y[j] = r.fails[j][c] ? 1.0 : 0.0;
    for (std::size_t p = 0; p < P; ++p) {
      std::vector<double> x(S);
      for (std::size_t j = 0; j < S; ++j) x[j] = r.drawn[j][p];
      r.sensitivity[c][p] = given_data_index(x, y);
    }
  }

  // The worst case found: over the corners of the ranges (when few enough) and the draws.
  WorstCase& w = r.worst;
  w.exact = false;
  w.beta_tau_max = std::numeric_limits<double>::quiet_NaN();  // GHR's closed-form quantity
  for (double& m : w.margin) m = std::numeric_limits<double>::quiet_NaN();
  w.locally_stable = w.non_oscillatory = w.string_stable = true;
  double worst = -kInf;
  std::vector<double> worst_at;
  auto consider = [&](const Verdicts& v, const std::vector<double>& at) {
    w.locally_stable = w.locally_stable && !v.platoon[0];
    w.non_oscillatory = w.non_oscillatory && !v.platoon[1];
    w.string_stable = w.string_stable && !v.platoon[2];
    if (v.rightmost_re > worst || worst_at.empty()) {
      worst = v.rightmost_re;
      worst_at = at;
      w.critical_vehicle = v.critical_vehicle;
    }
  };
  for (std::size_t j = 0; j < S; ++j) consider(verdicts[j], r.drawn[j]);
  w.corners_searched = P <= kMaxCornerParameters;
  if (w.corners_searched)
    for (std::size_t corner = 0; corner < (std::size_t{1} << P); ++corner) {
      SampledCase c = nominal;
      std::vector<double> at(P);
      for (std::size_t p = 0; p < P; ++p) {
        const UncertainValue& u = s.uncertain[p].value;
        c.set(s.uncertain[p], at[p] = (corner >> p) & 1 ? u.upper() : u.lower());
      }
      consider(judge(c), at);
    }
  w.rightmost_re = worst;
  w.parameters.clear();
  for (std::size_t p = 0; p < P; ++p) w.parameters[s.uncertain[p].key()] = worst_at[p];
  if (ring) w.string_stable = true;  // not judged on a ring (robust.hpp)
}

}  // namespace ccfm::detail
