// ccfm robust: what uncertain drivers do to the platoon's guarantees.
#include <chrono>
#include <iostream>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/studies/robust.hpp"
#include "common.hpp"
#include "mpi_executor.hpp"
#include "python_runner.hpp"

namespace ccfm::cli {

namespace {
void print_robust(const Scenario& s, const RobustResult& r, bool simulated) {
  const WorstCase& w = r.worst;
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::cout << fmt::format("ccfm robust: {} ({} uncertain numbers, {} samples, seed {})\n\n", s.source,
                           r.parameters.size(), r.samples, r.seed);
  for (const auto& p : s.uncertain) std::cout << fmt::format("  {:<24} {}\n", p.key(), p.value.describe());
  const bool unbounded =
      std::any_of(s.uncertain.begin(), s.uncertain.end(), [](auto& p) { return !p.value.bounded(); });
  const char* quantile_note = unbounded ? " (unbounded distributions over their 0.1%-99.9% quantiles)" : "";
  if (r.route == "sampled") {
    // No closed form: what a search found, which is not a guarantee.
    std::cout << fmt::format("\nFound over the ranges{} by a search ({} draws{}; not a guarantee):\n", quantile_note,
                             r.samples, w.corners_searched ? " and every corner of the ranges" : "");
    for (int c = 0; c < 3; ++c)
      std::cout << fmt::format("  {:<16} {}\n", to_string(kCriteria[c]),
                               c == 2 && !r.string_judged ? "- (not judged on a ring)"
                               : (c == 0   ? w.locally_stable
                                  : c == 1 ? w.non_oscillatory
                                           : w.string_stable)
                                   ? "yes at every point searched"
                                   : "no");
    // In draw order, the first few (robust.json has them all).
    std::string at;
    constexpr std::size_t kShown = 6;
    for (std::size_t p = 0; p < std::min(kShown, r.parameters.size()); ++p)
      at += fmt::format("{}{} = {:.6g}", p ? ", " : "", r.parameters[p], w.parameters.at(r.parameters[p]));
    if (r.parameters.size() > kShown) at += fmt::format(" and {} more (robust.json)", r.parameters.size() - kShown);
    std::cout << fmt::format("  slowest point: largest Re of a rightmost root {:.4g} 1/s{} at {}\n",
                             w.rightmost_re.value_or(0.0),
                             w.critical_vehicle > 0 ? fmt::format(" (vehicle {})", w.critical_vehicle) : "", at);
  } else {
    std::cout << fmt::format("\nGuaranteed over the ranges{} (margin: the factor on alpha left at the worst case):\n",
                             quantile_note);
    for (int c = 0; c < 3; ++c)
      std::cout << fmt::format("  {:<16} {:<4} margin {:.4g}\n", to_string(kCriteria[c]),
                               yes(c == 0   ? w.locally_stable
                                   : c == 1 ? w.non_oscillatory
                                            : w.string_stable),
                               w.margin[c]);
    std::cout << fmt::format("  worst kappa*beta*tau {:.4g}; critical vehicle {}{}\n", w.beta_tau_max,
                             w.critical_vehicle,
                             w.exact ? ""
                                     : " (not in closed form: a grid search over tau and T with a lag, over alpha "
                                       "for m = 0 on the way)");
  }
  std::cout << "\nProbability of failing (95% Wilson interval):\n";
  const char* names[] = {"locally unstable", "oscillatory", "string unstable"};
  for (int c = 0; c < 3; ++c)
    if (c == 2 && !r.string_judged)
      std::cout << fmt::format("  {:<17} - (a ring's loop closes: its stability is the ring's, above)\n", names[c]);
    else
      std::cout << fmt::format("  {:<17} {:.4f}  [{:.4f}, {:.4f}]\n", names[c], r.failure[c].estimate,
                               r.failure[c].ci_low, r.failure[c].ci_high);
  if (r.collision)
    std::cout << fmt::format("  {:<17} {:.4f}  [{:.4f}, {:.4f}]  (simulated)\n", "collision", r.collision->estimate,
                             r.collision->ci_low, r.collision->ci_high);
  // Which equilibrium the verdicts are at, and how they relate to what the runs did.
  if (s.road.ring())
    std::cout << "  (verdicts at each draw's uniform flow: the speed at which its cars' spacings fill the ring)\n";
  else if (s.platoon.other_law())
    std::cout << "  (verdicts at the steady flow at the leader's final speed U: each follower at its law's s*(U))\n";
  else if (leaves_equilibrium(s))
    std::cout
        << (s.platoon.m() == 0.0
                ? "  (verdicts at each sample's worst equilibrium on the way: the spacings its own numbers settle "
                  "to, m = 0 invariant)\n"
                : "  (verdicts at the nominal spacings at the worst speed: for m != 0 only a simulation tells "
                  "the spacings a run reaches)\n");
  if (r.collision && !r.status.empty()) {
    std::size_t crashed = 0, flagged = 0;
    for (std::size_t j = 0; j < r.status.size(); ++j)
      if (r.status[j] == "collision") {
        ++crashed;
        flagged += r.fails[j][0] || r.fails[j][2];
      }
    if (crashed > 0)
      std::cout << fmt::format(
          "  Of the {} colliding samples the linear verdicts flag {} (unstable or string unstable){}.\n", crashed,
          flagged == crashed ? std::string("all") : fmt::format("{}", flagged),
          flagged == crashed ? ""
                             : ": a collision is nonlinear, and a platoon stable and string stable for small "
                               "disturbances can still collide in a large manoeuvre");
  }
  std::cout << fmt::format("\nFirst-order Sobol indices ({} estimator, +- standard error), largest per criterion:\n",
                           r.sensitivity_estimator);
  auto driver = [&](const char* name, const std::vector<SobolIndex>& row, double pf, const char* tail) {
    std::size_t best = 0;
    for (std::size_t p = 1; p < row.size(); ++p)
      if (row[p].index > row[best].index) best = p;
    if (row.empty() || (row[best].index == 0.0 && row[best].standard_error == 0.0))
      std::cout << fmt::format("  {:<17} - (the criterion never or always fails)\n", name);
    else if (pf >= 0.99 || pf <= 0.01)
      // Nearly every sample fails (or almost none does): no parameter's range decides it.
      std::cout << fmt::format("  {:<17} - (failure is {}: P = {:.4g}; {})\n", name,
                               pf >= 0.99 ? "near-certain" : "rare", pf,
                               pf >= 0.99 ? "the ranges fail it nearly everywhere, no parameter's range drives it"
                                          : "too few failures to tell which parameter drives them");
    else if (!row[best].informative)
      std::cout << fmt::format("  {:<17} - (not informative: largest {} {:.3f} +- {:.3f}; more samples narrow it)\n",
                               name, r.parameters[best], row[best].estimate, row[best].standard_error);
    else
      std::cout << fmt::format("  {:<17} {} {:.3f} +- {:.3f}{}\n", name, r.parameters[best], row[best].index,
                               row[best].standard_error, tail);
  };
  for (int c = 0; c < (r.string_judged ? 3 : 2); ++c)
    driver(names[c], r.sensitivity[static_cast<std::size_t>(c)], r.failure[c].estimate, "");
  if (r.collision)
    driver("collision", r.collision_sensitivity, r.collision->estimate, "  (given-data estimator, simulated samples)");
  if (simulated) {
    if (r.quantile_runs == 0)
      std::cout << "\nNo run completed: no quantiles (a run the model broke down in is not traffic).\n";
    else
      std::cout << fmt::format(
          "\nQuantiles over the {} of {} runs that completed (a run the model broke down in is not traffic; the "
          "figure draws the same):\n",
          r.quantile_runs, r.samples);
    for (const auto& [name, q] : r.quantiles) {
      if (r.quantile_runs == 0) break;
      const char* unit = name == "settling_time"         ? " s"
                         : name == "peak_relative_speed" ? " m/s"
                         : name == "min_headway"         ? " m"
                                                         : "";  // amplification: a ratio
      std::cout << fmt::format("  {:<20} p05 {:.4g}{}  p50 {:.4g}{}  p95 {:.4g}{}\n", name, q.p05, unit, q.p50, unit,
                               q.p95, unit);
    }
  }
}
}  // namespace

void register_robust(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "robust",
      "Uncertain drivers: guaranteed margins over the ranges, Monte Carlo failure probabilities, and "
      "which parameter drives them");
  struct Args {
    ScenarioArgs scenario;
    std::optional<std::string> samples, seed;  // checked here: CLI11 would wrap -1 to 2^64 - 1
    bool simulate = false, json = false, quiet = false, plot = false, force = false;
    unsigned threads = 0;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  a->scenario.add_to(*cmd);
  a->scenario.uses_ranges = true;
  cmd->add_option("--samples", a->samples, "Monte Carlo samples (default: [uncertainty] samples, 10000)");
  cmd->add_option("--seed", a->seed, "Random seed (default: [uncertainty] seed, 1)");
  cmd->add_flag("--simulate", a->simulate, "Also simulate every sample under the scenario's leader");
  cmd->add_option("--threads", a->threads, "Worker threads (default: every core)");
  cmd->add_option("--out", a->out, "Directory for robust.json, samples.csv and the figure robust.png/.svg");
  cmd->add_flag("--json", a->json, "Print robust.json to stdout");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress on stderr");
  cmd->add_flag("--force", a->force, "Run even when the estimated time or memory of the study exceeds this machine's");
  cmd->footer(
      "Numbers of the scenario given as { min = , max = } or { distribution = ..., ... } are uncertain; the\n"
      "results are identical for a seed whatever the thread count (each draw is a function of the seed, the\n"
      "sample and the parameter). Keys: docs/commands/robust.md.");
  cmd->callback([a, &exit_code] {
    const Scenario s = a->scenario.load();
    RobustOptions opt;
    opt.samples =
        a->samples ? static_cast<std::size_t>(integer_option("--samples", *a->samples, UncertaintySettings::kMinSamples,
                                                             UncertaintySettings::kMaxSamples))
                   : s.uncertainty.samples;
    opt.seed = a->seed
                   ? static_cast<std::uint64_t>(integer_option("--seed", *a->seed, 0, UncertaintySettings::kMaxSeed))
                   : s.uncertainty.seed;
    opt.simulate = a->simulate;
    opt.threads = a->threads;
    const StudyCase study = study_case(s);
    if (!a->force)
      check_study(fmt::format("robust's {} samples of {} uncertain number{}{}", opt.samples, s.uncertain.size(),
                              s.uncertain.size() == 1 ? "" : "s", opt.simulate ? " with --simulate" : ""),
                  estimate_robust(study, opt),
                  "use fewer --samples (or [uncertainty] samples) or fewer uncertain numbers" +
                      std::string(opt.simulate ? ", or shorten simulation.duration / lengthen simulation.step" : ""),
                  "pass --force");
    // Under mpirun the simulated samples are shared among the ranks, and rank 0 reports.
    const std::unique_ptr<PointExecutor> executor = make_executor(a->threads);
    opt.executor = executor.get();
    std::optional<OutputSet> out;
    if (!a->out.empty() && executor->reports()) out.emplace(a->out);
    const auto start = std::chrono::steady_clock::now();
    auto last = start;
    const RobustResult r = analyze_robust(study, opt, [&](std::size_t done, std::size_t total) {
      const auto now = std::chrono::steady_clock::now();
      if (!a->quiet && now - last > std::chrono::seconds(2)) {
        last = now;
        std::cerr << fmt::format("robust: {}/{} samples\n", done, total);
      }
    });
    if (!executor->reports()) {
      exit_code = kOk;
      return;
    }
    const nlohmann::json doc = robust_json(s, r);
    if (out) {
      AtomicFile json_file(out->dir() / "robust.json"), csv_file(out->dir() / "samples.csv");
      json_file.write(doc.dump(2) + "\n");
      csv_file.write(robust_samples_csv(r, opt.simulate));
      out->add(json_file);
      out->add(csv_file);
      out->commit();
    }
    if (a->json)
      std::cout << doc.dump(2) << "\n";
    else
      print_robust(s, r, opt.simulate);
    exit_code = kOk;
    // The figure (robust.png/.svg) from the files just written, by the Python package.
    // The two files are the results; a figure that cannot be drawn is a warning.
    if (out)
      if (const int rc = run_python({"plot-robust", out->dir().string()}); rc != 0)
        std::cerr << "ccfm: warning: robust.png not drawn (python3 -m ccfm plot-robust exited " << rc
                  << "); robust.json and samples.csv are complete\n";
  });
}

}  // namespace ccfm::cli
