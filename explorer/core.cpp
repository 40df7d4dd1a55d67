// The explorer's core: ccfm's own analysis and simulator, compiled to
// WebAssembly, behind the few calls the page makes as a slider moves. Every call
// takes and returns text (TOML in, JSON out) except the trajectory, whose
// arrays go to JavaScript as typed views (copied there at once).
#include <emscripten/bind.h>
#include <emscripten/val.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "ccfm/core/error.hpp"
#include "ccfm/io/report.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/delay_loop.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/ring_analysis.hpp"
#include "ccfm/model/laws/ghr.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/numerics/spectrum.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/plausibility.hpp"
#include "ccfm/sim/simulate.hpp"
#include "ccfm/version.hpp"

using namespace ccfm;
using emscripten::val;

namespace {

std::string error_json(const std::exception& e) { return nlohmann::json{{"error", e.what()}}.dump(); }

// The page's ring analysis: a heterogeneous ring of any size continued from its
// mean cars (docs/ring.md), as ccfm analyze does beyond 24 cars: the full loop of
// 22 distinct cars takes 0.7 s, too long for a slider.
RingAnalysis page_ring(const Scenario& s) { return analyze_ring(s.platoon, s.road, {.full_loop_up_to = 0}); }

// `ccfm analyze --json`'s per-vehicle and platoon numbers (the same report code);
// on a ring each car's own loop behind a steady predecessor, and the closed
// loop's verdict (`ring`), which is the platoon's.
std::string analyze(const std::string& toml) {
  try {
    const Scenario s = parse_scenario(toml, "<explorer>");
    if (s.road.ring()) {
      nlohmann::json doc = s.platoon.other_law()
                               ? law_linear_json(s.platoon, analyze_law_linear(s.platoon, s.road.speed))
                               : linear_json(analyze_linear(s.platoon, s.road.speed, LinearOptions{false}));
      add_ring(doc, page_ring(s));
      return doc.dump();
    }
    if (s.platoon.other_law()) {
      // Another law: each follower at its s*(U), and over the run (as ccfm analyze --json).
      nlohmann::json doc = law_linear_json(s.platoon, analyze_law_linear(s.platoon, s.leader.final_speed()));
      doc["platoon"]["operating_range"] = operating_range_json(analyze_law_operating_range(s));
      return doc.dump();
    }
    const PlatoonLinear lin = analyze_linear(s.platoon, s.leader.final_speed(), LinearOptions{false});
    return linear_json(lin, analyze_operating_range(s, {.at_nominal = &lin})).dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// The rightmost roots of one loop: Lambert W branches 0, +-1, .. for T = 0,
// the spectrum engine with a lag.
std::string roots(double gain, double tau, double lag) {
  try {
    nlohmann::json out = nlohmann::json::array();
    if (lag == 0.0) {
      const DelayLoop loop{gain, tau, 0.0};
      for (int k = -4; k <= 4; ++k) {
        const auto z = characteristic_root(loop, k);
        out.push_back({z.real(), z.imag()});
      }
    } else {
      SpectrumOptions opt;
      opt.min_real = -6.0 / std::max(tau, 0.05);
      for (const auto& r : characteristic_roots(loop_system({gain, tau, lag}), opt))
        out.push_back({r.lambda.real(), r.lambda.imag()});
    }
    return out.dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// A ring's rightmost roots: for identical cars the rightmost of each mode k =
// 0..N/2 ([re, im, k]), for others the closed loop's rightmost ([re, im, mode]).
std::string ring_roots(const std::string& toml) {
  try {
    const Scenario s = parse_scenario(toml, "<explorer>");
    const RingAnalysis r = page_ring(s);
    nlohmann::json out = nlohmann::json::array();
    if (r.identical) {
      const FollowerLoop loop = follower_loops(s.platoon, s.road.speed)[0];
      const std::size_t N = s.platoon.size();
      for (std::size_t k = 0; k <= N / 2; ++k) {
        // Mode 0's zero root is the continuum's (GHR: the ring's other speeds), not dynamics.
        for (const auto& root : characteristic_roots(
                 ring_mode_system(loop, 2 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(N)))) {
          if (std::abs(root.lambda) < 1e-9) continue;
          out.push_back({root.lambda.real(), root.lambda.imag(), k});
          break;
        }
      }
    } else {
      out.push_back({r.rightmost_root.real(), r.rightmost_root.imag(), r.critical_mode});
    }
    return out.dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// The laws besides GHR and their parameter tables (key, unit, allowed range,
// default), for the page's law selector: its sliders are checked against these.
std::string laws_table() {
  nlohmann::json out = nlohmann::json::array();
  for_each_other_law([&](auto law) {
    using L = typename decltype(law)::type;
    if constexpr (!std::is_same_v<L, laws::Custom>) {
      nlohmann::json keys = nlohmann::json::array();
      for (const auto& k : L{}.parameters())
        keys.push_back({{"key", std::string(k.key)},
                        {"unit", std::string(k.unit)},
                        {"lo", k.lo},
                        {"hi", std::isfinite(k.hi) ? nlohmann::json(k.hi) : nlohmann::json(nullptr)},
                        {"default", k.default_value ? nlohmann::json(*k.default_value) : nlohmann::json(nullptr)}});
      out.push_back({{"name", std::string(L::kName)}, {"keys", keys}});
    }
  });
  return out.dump();
}

// Follower i's rightmost roots under another law (its loop at s*(U), the spectrum engine).
std::string law_roots(const std::string& toml, int vehicle) {
  try {
    const Scenario s = parse_scenario(toml, "<explorer>");
    const double U = s.road.ring() ? s.road.speed : s.leader.final_speed();
    const FollowerLoop loop = follower_loops(s.platoon, U).at(static_cast<std::size_t>(vehicle - 1));
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : characteristic_roots(follower_system(loop))) out.push_back({r.lambda.real(), r.lambda.imag()});
    return out.dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// Another law's regime map for follower i: its loop's verdict rank (law_linearisation.hpp:
// 0 stable, non-oscillatory, string stable .. 4 unstable) at the centres of a grid of its
// delay over (0, tau_max] and of one of its keys over [lo, hi] (row r: the key's r-th
// cell), the rest as in the scenario, at U (a ring's: its flow's speed).
std::string law_map(const std::string& toml, int vehicle, const std::string& key, double lo, double hi, double tau_max,
                    int points) {
  try {
    const Scenario s = parse_scenario(toml, "<explorer>");
    const auto i = static_cast<std::size_t>(vehicle - 1);
    const double U = s.road.ring() ? s.road.speed : s.leader.final_speed();
    nlohmann::json rank = nlohmann::json::array();
    std::visit(
        [&](const auto& lf) {
          const auto& table = lf.law.parameters();
          const auto it = std::find_if(table.begin(), table.end(), [&](const auto& k) { return k.key == key; });
          if (it == table.end()) throw InputError("law_map: " + key + " is not a key of " + std::string(lf.law.kName));
          const Vehicle& v = s.platoon.follower(vehicle);
          for (int a = 0; a < points; ++a) {
            nlohmann::json row = nlohmann::json::array();
            auto p = lf.params.at(i);
            p.*(it->member) = lo + (hi - lo) * (a + 0.5) / points;
            const EquilibriumSpacing e = lf.law.equilibrium(p, U);
            for (int t = 0; t < points; ++t) {
              const double tau = tau_max * (t + 0.5) / points;
              if (e.kind != EquilibriumSpacing::Kind::Spacing) {
                row.push_back(nullptr);  // no steady flow at U there
                continue;
              }
              FollowerLoop loop = follower_loop(lf.law, p, e.spacing, U, tau, v.actuator_lag);
              const double k = s.platoon.kappa();
              loop.d = {k * loop.d.s, k * loop.d.v, k * loop.d.dv, k * loop.d.v_now};
              row.push_back(verdict_rank(analyze_loop(loop)));
            }
            rank.push_back(row);
          }
        },
        *s.platoon.other_law());
    return nlohmann::json{{"rank", rank}}.dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// kappa beta* tau where N identical cars' ring loses stability without lag
// (mode 1), for the regime map's ring boundary.
double ring_boundary(int N) { return ghr_ring_boundary_beta_tau(static_cast<std::size_t>(N)); }

// The three thresholds on the gain kappa beta* over a grid of tau (s), for
// the regime map: non-oscillatory, string stable, locally stable.
std::string thresholds(double tau_max, int points, double lag) {
  try {
    nlohmann::json tau = nlohmann::json::array(), merge = nlohmann::json::array(), string = nlohmann::json::array(),
                   cr = nlohmann::json::array();
    for (int k = 1; k <= points; ++k) {
      const double t = tau_max * k / points;
      tau.push_back(t);
      merge.push_back(non_oscillatory_gain(t, lag));
      string.push_back(string_stable_gain(t, lag));
      cr.push_back(critical_gain(t, lag));
    }
    return nlohmann::json{{"tau", tau}, {"non_oscillatory", merge}, {"string_stable", string}, {"critical", cr}}.dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// alpha per unit of gain kappa beta* at speed U and headway b: the regime map's
// axis from the thresholds on the gain (beta* is the library's, not the page's).
double alpha_per_gain(double m, double l, double kappa, double U, double b) {
  return 1.0 / (kappa * laws::ghr_beta_star(1.0, m, l, U, b));
}

// The scenario's numbers, for importing a pasted TOML into the controls.
// The page draws at most this many followers (its N slider's maximum).
constexpr std::size_t kPageFollowers = 100;

std::string parse(const std::string& toml) {
  try {
    const Scenario s = parse_scenario(toml, "<pasted>");
    // Refused before their table is built: a million followers' JSON once ran the page out of memory.
    if (s.platoon.size() > kPageFollowers)
      return nlohmann::json{{"error", "the scenario has " + std::to_string(s.platoon.size()) +
                                          " followers; the page draws at most " + std::to_string(kPageFollowers) +
                                          " (ccfm analyze and ccfm simulate take up to 1e6)"}}
          .dump();
    // The page's sliders are GHR's on an open road: another law's keys or a ring
    // would be dropped silently (a law's cars read as GHR's with alpha = 1).
    if (std::get_if<LawFollowers<laws::Custom>>(s.platoon.other_law()))
      return nlohmann::json{{"error",
                             "Not imported: [model] law = \"custom\": the page has no field for an "
                             "expression. ccfm analyze and ccfm simulate take it as it is."}}
          .dump();
    nlohmann::json v = nlohmann::json::array();
    for (std::size_t i = 1; i <= s.platoon.size(); ++i) {
      const Vehicle& f = s.platoon.follower(i);
      nlohmann::json row{{"alpha", f.alpha}, {"tau", f.tau}, {"headway", f.headway}, {"actuator_lag", f.actuator_lag}};
      // Another law: its keys (GHR's alpha then means nothing).
      if (const OtherLaw* law = s.platoon.other_law())
        std::visit(
            [&](const auto& lf) {
              nlohmann::json keys = nlohmann::json::object();
              for (const auto& k : lf.law.parameters()) keys[std::string(k.key)] = lf.params[i - 1].*k.member;
              row["law"] = keys;
            },
            *law);
      v.push_back(row);
    }
    nlohmann::json leader{{"profile", s.leader.name()}, {"final_speed", s.leader.final_speed()}};
    if (const auto* d = std::get_if<SpeedDip>(&s.leader.kind()))
      leader["depth"] = d->depth, leader["time"] = d->time, leader["duration"] = d->duration;
    if (const auto* st = std::get_if<SpeedStep>(&s.leader.kind()))
      leader["depth"] = st->initial_speed - st->speed, leader["time"] = st->time;
    nlohmann::json out{{"m", s.platoon.m()},
                       {"l", s.platoon.l()},
                       {"kappa", s.platoon.kappa()},
                       {"leader", leader},
                       {"vehicles", v},
                       {"duration", s.simulation.duration},
                       {"road", s.road.ring() ? "ring" : "open"},
                       {"law", s.platoon.law_name()}};
    if (s.road.ring()) {
      // The page's ring: its speed, and its kick (car 1's speed over the history).
      out["ring_speed"] = s.road.speed;
      out["ring_length"] = s.road.length;
      const auto& k = s.simulation.perturbation;
      out["kick"] = k ? nlohmann::json{{"vehicle", k->vehicle}, {"speed", k->speed}, {"headway", k->headway}}
                      : nlohmann::json(nullptr);
    }
    return out.dump();
  } catch (const std::exception& e) {
    return error_json(e);
  }
}

// The run: a trajectory sampled every `every` s, and how it ended.
std::vector<double> g_time, g_position, g_speed;  // kept until the next run: the views point here
val simulate_scenario(const std::string& toml, double every) {
  val out = val::object();
  try {
    const Scenario s = parse_scenario(toml, "<explorer>");
    TrajectoryRecorder rec(every);
    PlausibilityObserver plausible(s.platoon.size());
    ObserverList both({&rec, &plausible});
    const SimulationResult r = simulate(s, both);
    g_time = std::move(rec.time);
    g_position = std::move(rec.position);
    g_speed = std::move(rec.speed);
    out.set("vehicles", static_cast<int>(rec.vehicles()));
    out.set("time", val(emscripten::typed_memory_view(g_time.size(), g_time.data())));
    out.set("position", val(emscripten::typed_memory_view(g_position.size(), g_position.data())));
    out.set("speed", val(emscripten::typed_memory_view(g_speed.size(), g_speed.data())));
    out.set("cause", to_string(r.stop.cause));
    out.set("stop_time", r.stop.time);
    out.set("stop_vehicle", static_cast<int>(r.stop.vehicle));
    out.set("message", r.stop.message);
    // Where the run left what traffic does (a car reversing, braking or accelerating beyond a car's).
    std::string flags;
    for (const PlausibilityFlag& f : plausible.result()) flags += (flags.empty() ? "" : "; ") + f.message;
    out.set("flags", flags);
  } catch (const std::exception& e) {
    out.set("error", std::string(e.what()));
  }
  return out;
}

std::string core_version() { return version; }

}  // namespace

EMSCRIPTEN_BINDINGS(ccfm_core) {
  emscripten::function("analyze", &analyze);
  emscripten::function("roots", &roots);
  emscripten::function("thresholds", &thresholds);
  emscripten::function("ring_roots", &ring_roots);
  emscripten::function("ring_boundary", &ring_boundary);
  emscripten::function("laws", &laws_table);
  emscripten::function("law_roots", &law_roots);
  emscripten::function("law_map", &law_map);
  emscripten::function("alpha_per_gain", &alpha_per_gain);
  emscripten::function("parse", &parse);
  emscripten::function("simulate", &simulate_scenario);
  emscripten::function("version", &core_version);
}
