// ccfm design: the sensitivity ranges of the paper's design guideline.
#include <iostream>
#include <optional>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/io/report.hpp"
#include "ccfm/linear/design.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "common.hpp"

namespace ccfm::cli {

void register_design(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "design",
      "Sensitivity (alpha) ranges that are non-oscillatory, string stable and stable, and the fastest one,\n"
      "for each follower's delay and headway in the scenario (or for the values given by flags)");
  struct Args {
    ScenarioArgs scenario;
    std::optional<double> tau, speed, headway, m, l, lag;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  a->scenario.add_to(*cmd);
  cmd->add_option("--tau", a->tau, "Reaction delay (s); with the other flags, replaces the scenario's vehicles");
  cmd->add_option("--speed", a->speed, "Leader's final speed U (m/s)");
  cmd->add_option("--headway", a->headway, "Equilibrium headway b (m)");
  cmd->add_option("--m", a->m, "Speed exponent m");
  cmd->add_option("--l", a->l, "Headway exponent l");
  cmd->add_option("--lag", a->lag, "Actuator lag T (s), for every row (default: each vehicle's actuator_lag)");
  cmd->add_flag("--json", a->json, "Print the results as JSON");
  cmd->callback([a, &exit_code] {
    const Scenario s = a->scenario.load();
    s.platoon.require_ghr("ccfm design");
    // Without --speed, design for the worst speed the leader's profile visits: a
    // range that is string stable at the final speed may not be at the others.
    const OperatingRange range = analyze_operating_range(s);
    const double m_used = a->m.value_or(s.platoon.m());
    double design_speed = s.leader.final_speed();
    std::string basis = "the leader's final speed";
    if (!a->speed && m_used != 0.0 && range.min_speed != range.max_speed) {
      const double worst = m_used > 0 ? range.max_speed : range.min_speed;
      if (worst >= ranges::kSpeedMin) {
        design_speed = worst;
        basis = std::string("the worst speed the leader's profile visits (m ") +
                (m_used > 0 ? "> 0: the highest" : "< 0: the lowest") + ")";
      } else {
        basis =
            "the leader's final speed (its profile passes 0 m/s, where u^m is infinite for m < 0: no alpha is stable "
            "there)";
      }
    }
    if (a->speed) basis = "--speed", design_speed = *a->speed;
    // For m = 0 the speed does not enter beta*, but the spacing does: without
    // --headway each row is at the spacing its follower settles to at the worst
    // speed (the invariant's, which itself depends on alpha: the bounds hold for
    // a spacing near that one).
    const bool settled = !a->headway && !a->tau && m_used == 0.0 && range.transient &&
                         range.basis == SpacingBasis::Invariant && !range.spacing_at_worst.empty();
    const std::string headway_basis = a->headway ? "--headway"
                                      : settled  ? "the spacing each follower settles to at " +
                                                      format_brief(range.worst_speed) +
                                                      " m/s (m = 0 invariant, at its scenario alpha)"
                                                : "each follower's headway b";
    auto row_headway = [&](std::size_t i) {
      return a->headway ? *a->headway : settled ? range.spacing_at_worst[i] : s.platoon.follower(i + 1).headway;
    };
    std::vector<DesignQuery> queries;
    if (a->tau) {
      queries.push_back({*a->tau, a->speed.value_or(design_speed), a->headway.value_or(s.platoon.follower(1).headway),
                         a->m.value_or(s.platoon.m()), a->l.value_or(s.platoon.l()), s.platoon.kappa(),
                         a->lag.value_or(s.platoon.follower(1).actuator_lag)});
    } else {
      for (std::size_t i = 0; i < s.platoon.size(); ++i) {
        const Vehicle& v = s.platoon.followers()[i];
        queries.push_back({v.tau, a->speed.value_or(design_speed), row_headway(i), a->m.value_or(s.platoon.m()),
                           a->l.value_or(s.platoon.l()), s.platoon.kappa(), a->lag.value_or(v.actuator_lag)});
      }
    }
    bool lagged = false;
    for (const auto& q : queries) lagged = lagged || q.lag > 0;
    // Every query is validated before anything is printed: an error leaves no half table.
    std::vector<SensitivityRanges> results;
    for (const auto& q : queries) results.push_back(design_sensitivity(q));
    nlohmann::json out = nlohmann::json::array();
    if (!a->json)
      std::cout << fmt::format("{:>4} {:>8} {:>8} {:>8} {:>8} {:>18} {:>16} {:>12} {:>14} {:>10}\n", "row", "tau[s]",
                               "T[s]", "U[m/s]", "b[m]", "non-osc alpha <=", "string alpha <=", "stable <",
                               "fastest alpha", "rate[1/s]");
    for (std::size_t j = 0; j < queries.size(); ++j) {
      const auto& q = queries[j];
      const SensitivityRanges& r = results[j];
      if (a->json) {
        out.push_back(design_json(q, r));
        out.back()["speed_basis"] = basis;
        out.back()["headway_basis"] = headway_basis;
      } else {
        std::cout << fmt::format(
            "{:>4} {:>8.4g} {:>8.4g} {:>8.4g} {:>8.4g} {:>18.5g} {:>16.5g} {:>12.5g} {:>14.5g} {:>10.4g}\n", j + 1,
            q.tau, q.lag, q.speed, q.headway, r.non_oscillatory_max, r.string_stable_max, r.stable_max, r.fastest_alpha,
            r.fastest_rate);
      }
    }
    if (!a->json) std::cout << fmt::format("\nSpeed U: {} m/s, {}. Headway b: {}.", design_speed, basis, headway_basis);
    if (!a->json && range.needs_simulation && !a->tau)
      std::cout << "\nThe scenario's run leaves its equilibrium (" << range.note
                << "): check the design with `ccfm simulate`.";
    if (a->json) {
      // The flags are part of what was designed: with --tau they replace the scenario's vehicles.
      nlohmann::json provenance = provenance_json(s), flags = nlohmann::json::object();
      const std::vector<std::pair<const char*, std::optional<double>>> given{
          {"tau", a->tau}, {"speed", a->speed}, {"headway", a->headway}, {"m", a->m}, {"l", a->l}, {"lag", a->lag}};
      for (const auto& [name, v] : given)
        if (v) flags[name] = *v;
      if (!flags.empty()) {  // only then: a run from the scenario alone keeps its provenance as it was
        provenance["flags"] = flags;
        provenance["flags_replace_vehicles"] = a->tau.has_value();
      }
      std::cout << nlohmann::json{{"rows", out}, {"provenance", provenance}}.dump(2) << "\n";
    } else {
      std::cout << "\nalpha in (0, non-osc]: monotone settling; (non-osc, string]: oscillatory but no amplification "
                   "down the platoon;\n(string, stable): amplifies disturbances; >= stable: unstable. The fastest "
                   "convergence (rate 1/tau) is at g*tau = 1/e.\n";
    }
    if (!a->json && lagged)
      std::cout << "With an actuator lag T the bounds are on the gain g = kappa alpha U^m / b^l: non-oscillatory up "
                   "to where the two\nreal roots merge, string stable g (tau + T) <= 1/2, stable below the lagged "
                   "crossing; the fastest alpha is the merge\n(docs/actuator-lag.md).\n";
    exit_code = kOk;
  });
}

}  // namespace ccfm::cli
