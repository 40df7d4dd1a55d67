#include "ccfm/linear/law_design.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "ccfm/core/error.hpp"
#include "ccfm/core/ranges.hpp"
#include "ccfm/linear/law_linearisation.hpp"
#include "linear/golden_section.hpp"

namespace ccfm {

namespace {
// The key's unit and range (the vehicle's delay, or a key of the law's table), and a
// function giving the one-follower platoon at a value of it.
struct Knob {
  std::string unit;
  double lo, hi;
  bool lo_open, hi_open;
  double value;
  std::function<Platoon(double)> at;
};

Knob knob(const Platoon& p, std::size_t vehicle, const std::string& key) {
  const OtherLaw* law = p.other_law();
  if (!law) throw ValidationError("model.law", "\"ghr\"", "must be another law for design --parameter");
  const Vehicle v = p.follower(vehicle);
  const double kappa = p.kappa();
  return std::visit(
      [&](const auto& lf) -> Knob {
        using LF = std::decay_t<decltype(lf)>;
        const auto params = lf.params[vehicle - 1];
        const auto alone = [law = lf.law, kappa](typename LF::law_type::Params q, Vehicle w) {
          return Platoon(OtherLaw{LF{law, {q}}}, kappa, {w});
        };
        if (key == "tau")
          return {"s", 0.0, ranges::kTauMax, false, false, v.tau, [=](double x) {
                    Vehicle w = v;
                    w.tau = x < ranges::kTauMinPositive ? 0.0 : x;
                    return alone(params, w);
                  }};
        std::string keys = "tau";
        for (const auto& k : lf.law.parameters()) {
          keys += ", " + std::string(k.key);
          if (k.key != key) continue;
          return {std::string(k.unit), k.lo, k.hi, k.lo_open, k.hi_open, params.*k.member, [=](double x) {
                    auto q = params;
                    q.*k.member = x;
                    return alone(q, v);
                  }};
        }
        throw ValidationError("--parameter", key,
                              "must be a key of the " + std::string(lf.law.kName) + " law: " + keys);
      },
      *law);
}
}  // namespace

std::pair<double, double> default_design_range(const Platoon& p, std::size_t vehicle, const std::string& key) {
  const Knob k = knob(p, vehicle, key);
  if (k.value == 0) return {std::max(k.lo, 0.0), std::min(k.hi, 1.0)};
  double lo = std::min(k.value / 4, k.value * 4), hi = std::max(k.value / 4, k.value * 4);
  lo = std::max(lo, k.lo), hi = std::min(hi, k.hi);
  return {lo, hi};
}

ParameterDesign design_parameter(const Platoon& p, std::size_t vehicle, const std::string& key, double U, double from,
                                 double to) {
  const Knob k = knob(p, vehicle, key);
  ParameterDesign out;
  out.key = key;
  out.unit = k.unit;
  out.vehicle = vehicle;
  out.value = k.value;
  out.from = from;
  out.to = to;
  if (!(from < to))
    throw ValidationError("--from", format_number(from), "must be below --to (" + format_number(to) + ")");
  for (const double x : {from, to}) require_range("--parameter " + key, x, k.lo, k.lo_open, k.hi, k.hi_open);
  // A value at which the law has no steady flow at U holds no verdict.
  const auto verdicts = [&](double x) {
    try {
      return analyze_loop(follower_loops(k.at(x), U).front());
    } catch (const ValidationError&) {
      return LoopAnalysis{};
    }
  };
  constexpr int kPoints = 121;
  const bool geometric = from > 0 && to / from > 10;
  std::vector<double> xs(kPoints);
  for (int j = 0; j < kPoints; ++j) {
    const double f = static_cast<double>(j) / (kPoints - 1);
    xs[static_cast<std::size_t>(j)] = geometric ? from * std::pow(to / from, f) : from + (to - from) * f;
  }
  xs.back() = to;
  std::vector<LoopAnalysis> ls;
  ls.reserve(xs.size());
  for (const double x : xs) ls.push_back(verdicts(x));
  // Each verdict's intervals: its runs on the grid, each edge refined between the two neighbours.
  const auto intervals = [&](bool LoopAnalysis::*holds) {
    std::vector<std::pair<double, double>> spans;
    const auto edge = [&](double a, double b) {
      const bool at_a = verdicts(a).*holds;
      for (int it = 0; it < 200 && b - a > 1e-9 * (to - from); ++it) {
        const double m = 0.5 * (a + b);
        (verdicts(m).*holds == at_a ? a : b) = m;
      }
      return 0.5 * (a + b);
    };
    bool open = false;
    double start = from;
    for (std::size_t j = 0; j < xs.size(); ++j) {
      const bool h = ls[j].*holds;
      if (h && !open) start = j == 0 ? xs[0] : edge(xs[j - 1], xs[j]), open = true;
      if (!h && open) {
        spans.push_back({start, edge(xs[j - 1], xs[j])});
        open = false;
      }
    }
    if (open) spans.push_back({start, to});
    return spans;
  };
  out.locally_stable = intervals(&LoopAnalysis::locally_stable);
  out.non_oscillatory = intervals(&LoopAnalysis::non_oscillatory);
  out.string_stable = intervals(&LoopAnalysis::string_stable);
  std::optional<std::size_t> best;
  for (std::size_t j = 0; j < xs.size(); ++j)
    if (ls[j].locally_stable && (!best || ls[j].convergence_rate > ls[*best].convergence_rate)) best = j;
  if (best) {
    const std::size_t j = *best;
    const double a = xs[j == 0 ? 0 : j - 1], b = xs[std::min(j + 1, xs.size() - 1)];
    const auto rate = [&](double x) {
      const LoopAnalysis l = verdicts(x);
      return l.locally_stable ? l.convergence_rate : -1.0;
    };
    auto [x, r] = detail::golden_section_maximum(rate, a, b);
    // A maximum at an end of the range is that end (the search only approaches it).
    for (const double end : {from, to})
      if (std::abs(x - end) <= 1e-6 * (b - a)) x = end, r = rate(end);
    if (key == "tau" && x < ranges::kTauMinPositive) x = 0.0;  // the knob's own rounding: below it, no delay
    out.fastest = r >= ls[j].convergence_rate ? x : xs[j];
    out.fastest_rate = std::max(r, ls[j].convergence_rate);
  }
  return out;
}

}  // namespace ccfm
