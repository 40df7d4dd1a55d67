// ccfm analyze: the linear results of paper Secs. 3-7 for every follower.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>

#include <fmt/format.h>

#include "ccfm/io/report.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "common.hpp"

namespace ccfm::cli {

namespace {

std::string opt(std::optional<double> x, const char* spec = "{:.4g}") {
  return x && std::isfinite(*x) ? fmt::format(fmt::runtime(spec), *x) : std::string("-");
}

// Leader-to-vehicle amplification, where the platoon is locally stable up to that
// vehicle: the largest, and the tail's (GHR's rows and another law's alike).
template <class Row>
void print_leader_amplification(const std::vector<Row>& rows) {
  const Row* worst = nullptr;
  for (const Row& v : rows)
    if (v.leader_amplification && (!worst || *v.leader_amplification > *worst->leader_amplification)) worst = &v;
  if (!worst) return;
  std::cout << fmt::format("Leader-to-vehicle amplification: largest {:.4g} at vehicle {}; leader to tail {}.\n",
                           *worst->leader_amplification, worst->index,
                           rows.back().leader_amplification
                               ? fmt::format("{:.4g}", *rows.back().leader_amplification)
                               : std::string("undefined (a vehicle ahead of the tail is not locally stable)"));
}

// GHR's closed forms and operating range, or another law's generic route.
struct Analysis {
  PlatoonLinear linear;
  OperatingRange range;
  std::optional<PlatoonLawLinear> law;
  nlohmann::json law_doc = nullptr;  // its JSON, which names the law's parameters from the platoon
  std::optional<RingAnalysis> ring;  // on a ring road: the closed loop's verdict
};

// Another law's verdicts over the run: at each steady flow the leader's profile visits.
void print_law_operating_range(const OperatingRange& o) {
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  if (o.min_speed == o.max_speed) return;  // one speed: the table above is the run's
  std::cout << fmt::format("\nOver the run (the leader's speeds {:.4g} to {:.4g} m/s; {}):\n", o.min_speed, o.max_speed,
                           o.worst_rule);
  std::cout << fmt::format("  locally stable: {}; non-oscillatory: {}; string stable: {}.\n", yes(o.locally_stable),
                           yes(o.non_oscillatory), yes(o.string_stable));
  if (o.critical_vehicle > 0)
    std::cout << fmt::format("  Slowest at {:.4g} m/s: vehicle {} at its s* = {:.4g} m.\n", o.worst_speed,
                             o.critical_vehicle, o.worst_spacing);
  std::cout << fmt::format("  ({}.)\n", o.note);
}

// On a ring: the closed loop's spectrum, which decides; the table above is each car's own loop.
void print_ring(const Scenario& s, const RingAnalysis& r) {
  const std::size_t N = s.platoon.size();
  double lo = r.spacing.front(), hi = lo;
  for (double x : r.spacing) lo = std::min(lo, x), hi = std::max(hi, x);
  std::cout << fmt::format("\nRing: {} on {:g} m. Uniform flow {:.4g} m/s ({:.4g} km/h), spacing {} ({}).\n",
                           plural(N, "car"), s.road.length, r.speed, r.speed * 3.6,
                           lo == hi ? fmt::format("{:.4g} m", lo) : fmt::format("{:.4g}-{:.4g} m", lo, hi),
                           s.platoon.other_law()
                               ? "the laws' equilibrium spacings summing to the length"
                               : "length / N at the given road.speed: GHR's equilibria are a continuum");
  std::cout << fmt::format("  The closed loop ({}): rightmost root {:.6g} +- {:.6g}i 1/s, in mode k = {} ({}).\n",
                           r.identical ? fmt::format("wave numbers k = 0..{}, identical cars", N / 2)
                                       : fmt::format("the full loop of {} cars' states, heterogeneous cars", N),
                           r.rightmost_root.real(), r.omega, r.critical_mode,
                           r.critical_mode == 0 ? std::string("the ring's common speed")
                                                : plural(r.critical_mode, "wave") + " round the ring");
  std::cout << fmt::format("  Locally stable: {}; convergence rate {:.4g} 1/s.\n", r.locally_stable ? "yes" : "no",
                           r.convergence_rate);
  if (r.wave_speed)
    std::cout << fmt::format(
        "  The critical mode's crests travel at {:.4g} m/s ({:.4g} km/h) in the road frame{} (linear: at onset).\n",
        *r.wave_speed, *r.wave_speed * 3.6, *r.wave_speed < 0 ? ", backwards" : "");
  if (r.neutral_roots)
    std::cout << fmt::format("  {} at 0 excluded: a neutral family of uniform flows{}, not dynamics.\n",
                             plural(r.neutral_roots, "root"),
                             s.platoon.other_law() ? " (other ring lengths)" : " (GHR's other speeds)");
  std::cout << "  The table above is each car's own loop behind a steady predecessor (the open road's view); on the "
               "ring the closed loop's verdict is the platoon's.\n";
}

void print_law_table(const Scenario& s, const PlatoonLawLinear& r, bool all) {
  const Platoon& p = s.platoon;
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::cout << fmt::format("ccfm analyze: {} ({}; law {}, kappa = {}; leader final speed U = {} m/s)\n\n", s.source,
                           plural(p.size(), "follower"), r.law, p.kappa(), r.speed);
  std::cout << fmt::format("{:>4} {:>8} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8}  {}\n", "veh", "tau[s]",
                           "s*[m]", "f_s", "f_v", "f_dv", "f_vnow", "rate[1/s]", "tau_cr[s]", "kappa_cr", "|H|max",
                           "verdict");
  for (const auto& v : r.vehicles) {
    if (!row_shown(v.index, p.size(), all)) {
      if (v.index == 11)
        std::cout << fmt::format("{:>4}  ... {} rows not shown (--all shows every row)\n", "", p.size() - 13);
      continue;
    }
    const LoopAnalysis& l = v.loop;
    const std::string verdict = describe(l);
    std::cout << fmt::format(
        "{:>4} {:>8.4g} {:>8.4g} {:>9.4g} {:>9.4g} {:>9.4g} {:>9.4g} {:>9.4f} {:>9} {:>8} {:>8}  {}\n", v.index, v.tau,
        v.equilibrium_spacing, v.partials.s, v.partials.v, v.partials.dv, v.partials.v_now, l.convergence_rate,
        opt(v.tau_cr), opt(v.kappa_cr, "{:.4f}"), opt(l.peak ? std::optional(l.peak->gain) : std::nullopt, "{:.4f}"),
        verdict);
  }
  std::cout << fmt::format(
      "\nEach follower is linearised at its {} law's equilibrium spacing s*(U) behind a predecessor steady at U "
      "(f_* are kappa times the law's exact partial derivatives: f_s in 1/s^2, the others in 1/s); the verdicts hold "
      "near that steady flow only.\n",
      r.law);
  std::size_t off = 0;
  for (const auto& v : r.vehicles)
    if (p.follower(v.index).headway != v.equilibrium_spacing) ++off;
  if (off && !s.road.ring())  // a ring's spacings are its flow's, s*(U) to rounding
    std::cout << fmt::format(
        "{} start at a spacing other than s*(U) (a given headway, or s* at another start "
        "speed): the table is about the steady flow at U, not the start.\n",
        plural(off, "follower"));
  std::cout << fmt::format(
      "Platoon: critical vehicle {} (first to lose stability as kappa grows), slowest vehicle {}, "
      "convergence rate {:.4f} 1/s.\n",
      r.critical_vehicle ? std::to_string(*r.critical_vehicle) : std::string("none"), r.slowest_vehicle,
      r.convergence_rate);
  std::cout << fmt::format("         locally stable: {}; non-oscillatory: {}; string stable: {}.\n",
                           yes(r.locally_stable), yes(r.non_oscillatory), yes(r.string_stable));
  if (!s.road.ring()) print_leader_amplification(r.vehicles);  // a ring has no leader
  std::cout << "(tau_cr, kappa_cr: where the loop loses stability as the delay or kappa grows; '-' where it does "
               "not: unstable already, or stable at every value.)\n";
}

void print_operating_range(const Scenario& s, const PlatoonLinear& r, const OperatingRange& o) {
  if (s.road.ring()) return;  // the ring's flow is uniform and its verdict its own (print_ring)
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::cout << fmt::format(
      "\nThe table is at the nominal equilibrium: the leader's final speed U = {:g} m/s, each follower at its "
      "headway b.\n",
      s.leader.final_speed());
  if (!o.final_spacing.empty() && o.transient) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::size_t none = 0;
    for (const auto& h : o.final_spacing)
      if (h)
        lo = std::min(lo, *h), hi = std::max(hi, *h);
      else
        ++none;
    if (none == 0)
      std::cout << fmt::format(
          "Final equilibrium (m = 0 invariant, exact if the run settles): the followers settle at {:.4g}-{:.4g} m "
          "apart, not at b.\n",
          lo, hi);
    else
      std::cout << fmt::format(
          "Final equilibrium: {} of {} no positive spacing at U (m = 0 invariant): the "
          "platoon cannot settle.\n",
          none, plural(o.final_spacing.size(), "follower") + (none == 1 ? " has" : " have"));
  }
  if (o.transient) {  // a leader that changes speed is a transient too
    std::cout << fmt::format("Over the run ({} profile, speeds [{:.4g}, {:.4g}] m/s), at the worst equilibrium ",
                             s.leader.name(), o.min_speed, o.max_speed);
    if (std::isfinite(o.worst_beta_tau))
      std::cout << fmt::format("(speed {:.4g} m/s, vehicle {} at spacing {:.4g} m, kappa*beta*tau = {:.4g}):\n",
                               o.worst_speed, o.critical_vehicle, o.worst_spacing, o.worst_beta_tau);
    else
      std::cout << fmt::format("(speed {:.4g} m/s, vehicle {}: none there):\n", o.worst_speed, o.critical_vehicle);
    std::cout << fmt::format("  locally stable: {}; non-oscillatory: {}; string stable: {}.  ({}.)\n",
                             yes(o.locally_stable), yes(o.non_oscillatory), yes(o.string_stable), o.worst_rule);
    std::cout << "  " << o.note << ".\n";
  }
  const bool worse = (r.locally_stable && !o.locally_stable) || (r.string_stable && !o.string_stable) ||
                     (r.non_oscillatory && !o.non_oscillatory);
  if (worse && !std::isfinite(o.worst_beta_tau))
    std::cout << "Warning: the verdicts of the table do not hold over the run: there is no equilibrium at "
              << fmt::format("{:.4g} m/s", o.worst_speed) << ", a speed the leader's profile visits.\n";
  else if (worse)
    std::cout << fmt::format(
        "Warning: the verdicts of the table do not hold over the run: at the worst equilibrium the platoon is {}.\n",
        !o.locally_stable  ? "not locally stable"
        : !o.string_stable ? "not string stable"
                           : "oscillatory");
  if (o.needs_simulation)
    std::cout << "A simulation is needed: `ccfm simulate` on the same scenario tells what this run does; the linear "
                 "verdicts cannot.\n";
  if (!o.transient)
    std::cout << "The platoon starts at this equilibrium and the leader holds U: the headways stay at b.\n";
}

void print_open_table(const Scenario& s, const Analysis& a, bool all) {
  if (a.law) {
    print_law_table(s, *a.law, all);
    if (!s.road.ring()) print_law_operating_range(a.range);
    return;
  }
  const PlatoonLinear& r = a.linear;
  const Platoon& p = s.platoon;
  std::cout << fmt::format("ccfm analyze: {} ({}; m = {}, l = {}, kappa = {}; leader final speed U = {} m/s)\n\n",
                           s.source, plural(p.size(), "follower"), p.m(), p.l(), p.kappa(), s.leader.final_speed());
  std::cout << fmt::format("{:>4} {:>6} {:>8} {:>7} {:>9} {:>8} {:>9} {:>8} {:>8} {:>8} {:>7}  {}\n", "veh", "alpha*",
                           "tau[s]", "b[m]", "beta*[1/s]", "k*b*tau", "rate[1/s]", "tau*[s]", "tau_cr[s]", "kappa_cr",
                           "|H|max", "regime");
  for (const auto& v : r.vehicles) {
    if (!row_shown(v.index, p.size(), all)) {
      if (v.index == 11)
        std::cout << fmt::format("{:>4}  ... {} rows not shown (--all shows every row)\n", "", p.size() - 13);
      continue;
    }
    const Vehicle& veh = p.follower(v.index);
    std::cout << fmt::format(
        "{:>4} {:>6.3g} {:>8.4g} {:>7.4g} {:>10.4g} {:>8.4f} {:>9.4f} {:>8.4g} {:>9} {:>8} {:>7}  {}\n", v.index,
        veh.alpha, veh.tau, veh.headway, v.beta_star, v.beta_tau, v.convergence_rate, *v.tau_star_s, opt(v.tau_cr_s),
        opt(v.kappa_cr, "{:.4f}"), opt(v.peak_gain, "{:.4f}"), describe(v.regime));
  }
  if (!p.has_lag()) {
    std::cout << fmt::format(
        "\nThresholds on kappa*beta*tau: non-oscillatory <= 1/e = 0.3679, string stable <= 1/2, locally stable < pi/2 "
        "= 1.5708.\n");
  } else {
    std::cout << "\nActuator lags (T a' = a_cmd - a):";
    std::size_t shown = 0;
    for (const auto& v : p.followers())
      if (v.actuator_lag > 0 && ++shown <= 6) std::cout << fmt::format(" {}", v.actuator_lag);
    std::cout << (shown > 6 ? " ..." : "") << " s. With a lag the thresholds are not on kappa*beta*tau: each follower's"
              << "\nroots are those of T l^2 + l + g e^{-l tau} (rate, tau_cr, kappa_cr from them); string stable iff "
                 "g (tau + T) <= 1/2.\n";
  }
  std::cout << fmt::format(
      "Platoon: critical vehicle {} (first to lose stability), slowest vehicle {}, convergence rate {:.4f} 1/s.\n",
      r.critical_vehicle, r.slowest_vehicle, r.convergence_rate);
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::cout << fmt::format("         locally stable: {}; non-oscillatory: {}; string stable: {}.\n",
                           yes(r.locally_stable), yes(r.non_oscillatory), yes(r.string_stable));
  std::cout << "(* alpha in the model's units: m^(l-m) s^(m-1), so that alpha U^m / b^l is in 1/s.)\n";
  if (!s.road.ring()) print_leader_amplification(r.vehicles);  // a ring has no leader
  std::size_t on_boundary = 0;
  for (const auto& v : r.vehicles)
    if (v.on_boundary && ++on_boundary <= 3)
      std::cout << fmt::format(
          "Vehicle {} sits exactly on its Hopf boundary (kappa_cr = {:.6f}): a pair of roots at +-{:.4f}i rad/s; "
          "see `ccfm hopf` for what happens just past it.\n",
          v.index, *v.kappa_cr, *v.omega0_rad_s);
  if (on_boundary > 3) std::cout << fmt::format("... and {} more vehicles on their Hopf boundary.\n", on_boundary - 3);
  print_operating_range(s, r, a.range);
}

void print_table(const Scenario& s, const Analysis& a, bool all) {
  print_open_table(s, a, all);
  if (a.ring) print_ring(s, *a.ring);
}

}  // namespace

void register_analyze(CLI::App& app, int& exit_code) {
  add_report_command(
      app, "analyze", "Linear stability, oscillation, convergence rate and string stability per vehicle", exit_code,
      [](const Scenario& s) {
        // Progress on stderr for long platoons: every 2 s once the analysis has taken 2 s.
        const auto start = std::chrono::steady_clock::now();
        auto last = start;
        auto progress = [&](std::size_t done, std::size_t total) {
          const auto now = std::chrono::steady_clock::now();
          if (now - start < std::chrono::seconds(2) || now - last < std::chrono::seconds(2)) return;
          last = now;
          std::cerr << fmt::format("analyze: {:5.1f}%  ({} of {} vehicle passes, {:.1f} s elapsed)\n",
                                   100.0 * static_cast<double>(done) / static_cast<double>(total), done, total,
                                   std::chrono::duration<double>(now - start).count());
        };
        // On a ring the leader is a constant profile at the ring's speed: the same U.
        std::optional<RingAnalysis> ring;
        if (s.road.ring()) ring = analyze_ring(s.platoon, s.road);
        if (s.platoon.other_law()) {
          PlatoonLawLinear r = analyze_law_linear(s.platoon, s.leader.final_speed());
          nlohmann::json doc = law_linear_json(s.platoon, r);
          // A ring runs at its uniform flow; an open road over the leader's speeds.
          OperatingRange range;
          if (!s.road.ring()) {
            range = analyze_law_operating_range(s);
            doc["platoon"]["operating_range"] = operating_range_json(range);
          }
          return Analysis{{}, std::move(range), std::move(r), std::move(doc), std::move(ring)};
        }
        PlatoonLinear lin = analyze_linear(s.platoon, s.leader.final_speed(), progress);
        OperatingRange range = analyze_operating_range(s, {.at_nominal = &lin, .progress = progress});
        return Analysis{std::move(lin), std::move(range), std::nullopt, nullptr, std::move(ring)};
      },
      [](const Analysis& a) {
        nlohmann::json doc = a.law ? a.law_doc : linear_json(a.linear, a.range);
        if (a.ring) add_ring(doc, *a.ring);
        return doc;
      },
      print_table);
}

}  // namespace ccfm::cli
