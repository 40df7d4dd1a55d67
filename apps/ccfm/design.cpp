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
#include "ccfm/linear/law_design.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "common.hpp"

namespace ccfm::cli {

namespace {
std::string intervals_text(const std::vector<std::pair<double, double>>& v) {
  if (v.empty()) return "none";
  std::string out;
  for (const auto& [a, b] : v) out += (out.empty() ? "" : " u ") + fmt::format("[{:.4g}, {:.4g}]", a, b);
  return out;
}
// Another law: one parameter's ranges per follower (law_design.hpp), a run of
// identical followers computed once.
void design_law(const Scenario& s, const std::string& key, std::optional<double> from, std::optional<double> to,
                std::optional<double> speed, bool json) {
  const Platoon& p = s.platoon;
  const double U = speed.value_or(s.leader.final_speed());
  const auto same = [&](std::size_t i, std::size_t j) {
    if (!(p.follower(i) == p.follower(j))) return false;
    return std::visit(
        [&](const auto& lf) {
          for (const auto& k : lf.law.parameters())
            if (lf.params[i - 1].*k.member != lf.params[j - 1].*k.member) return false;
          return true;
        },
        *p.other_law());
  };
  std::vector<ParameterDesign> rows;
  for (std::size_t i = 1; i <= p.size(); ++i) {
    if (i > 1 && same(i, i - 1)) {
      rows.push_back(rows.back());
      rows.back().vehicle = i;
      continue;
    }
    const auto [lo, hi] = default_design_range(p, i, key);
    rows.push_back(design_parameter(p, i, key, U, from.value_or(lo), to.value_or(hi)));
  }
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const ParameterDesign& r : rows) out.push_back(parameter_design_json(r));
    std::cout << nlohmann::json{{"law", p.law_name()}, {"parameter", key}, {"unit", rows.front().unit},
                                {"speed", U},          {"rows", out},      {"provenance", provenance_json(s)}}
                     .dump(2)
              << "\n";
    return;
  }
  std::cout << fmt::format("ccfm design: {} (law {}, {} in {}, the others fixed; steady flow at U = {:g} m/s)\n\n",
                           s.source, p.law_name(), key, rows.front().unit, U);
  for (const ParameterDesign& r : rows) {
    if (!row_shown(r.vehicle, p.size(), false)) continue;
    std::cout << fmt::format("vehicle {} ({} = {:g} now, scanned [{:.4g}, {:.4g}]):\n", r.vehicle, key, r.value, r.from,
                             r.to);
    std::cout << fmt::format("  locally stable   {}\n  non-oscillatory  {}\n  string stable    {}\n",
                             intervals_text(r.locally_stable), intervals_text(r.non_oscillatory),
                             intervals_text(r.string_stable));
    if (r.fastest)
      std::cout << fmt::format("  fastest          {} = {:.5g} (rate {:.4g} 1/s)\n", key, *r.fastest, *r.fastest_rate);
  }
  std::cout << "\nEach vehicle is linearised at its law's s*(U) behind a steady predecessor (docs/laws.md); the "
               "intervals are where each verdict holds within the scanned range (--from, --to).\n";
}
}  // namespace

void register_design(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "design",
      "Sensitivity (alpha) ranges that are non-oscillatory, string stable and stable, and the fastest one,\n"
      "for each follower's delay and headway in the scenario (or for the values given by flags); under another\n"
      "law, the ranges of one of its keys (--parameter)");
  struct Args {
    ScenarioArgs scenario;
    std::optional<double> tau, speed, headway, m, l, lag, from, to;
    std::optional<std::string> parameter;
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
  cmd->add_option("--parameter", a->parameter,
                  "Another law than GHR: the key whose ranges to find, the others fixed (default: the law's first)");
  cmd->add_option("--from", a->from, "With --parameter: the start of the scanned range (default: value / 4)");
  cmd->add_option("--to", a->to, "With --parameter: the end of the scanned range (default: 4 value)");
  cmd->add_flag("--json", a->json, "Print the results as JSON");
  cmd->callback([a, &exit_code] {
    const Scenario s = a->scenario.load_open_road("ccfm design");
    if (const OtherLaw* law = s.platoon.other_law()) {
      for (const auto& [flag, given] : std::vector<std::pair<const char*, bool>>{{"--tau", a->tau.has_value()},
                                                                                 {"--headway", a->headway.has_value()},
                                                                                 {"--m", a->m.has_value()},
                                                                                 {"--l", a->l.has_value()},
                                                                                 {"--lag", a->lag.has_value()}})
        if (given)
          throw InputError(std::string(flag) + ": GHR's design flag; under the " + s.platoon.law_name() +
                           " law use --parameter KEY (with --from, --to, --speed)");
      const std::string key = a->parameter.value_or(
          std::visit([](const auto& lf) { return std::string(lf.law.parameters().front().key); }, *law));
      design_law(s, key, a->from, a->to, a->speed, a->json);
      exit_code = kOk;
      return;
    }
    if (a->parameter || a->from || a->to)
      throw InputError(
          "--parameter: for laws other than GHR; GHR's design gives alpha's ranges from the delay, speed "
          "and headway");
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
