// ccfm calibrate: the model's parameters from observed trajectories.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/io/calibration_report.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/studies/calibration.hpp"
#include "common.hpp"
#include "python_runner.hpp"

namespace ccfm::cli {

namespace {
void print_law_comparison(const CalibrationResult& r);

void print_calibration(const std::string& data, const CalibrationResult& r) {
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::cout << fmt::format("ccfm calibrate: {} ({} fitted, {} skipped)\n", data, r.vehicles.size(), r.skipped.size());
  std::cout << fmt::format("m = {:.6g}{}, l = {:.6g}{}\n\n", r.m,
                           r.m_fit ? fmt::format(" [{:.4g}, {:.4g}]", r.m_fit->ci_low, r.m_fit->ci_high) : " (fixed)",
                           r.l,
                           r.l_fit ? fmt::format(" [{:.4g}, {:.4g}]", r.l_fit->ci_low, r.l_fit->ci_high) : " (fixed)");
  const bool ghr_fitted = r.vehicles.empty() || r.vehicles.front().laws.empty() ||
                          std::any_of(r.vehicles.front().laws.begin(), r.vehicles.front().laws.end(),
                                      [](const LawCalibration& c) { return c.law == "ghr"; });
  if (!ghr_fitted) {
    print_law_comparison(r);
    for (const auto& f : r.vehicles)
      for (const auto& w : f.warnings) std::cout << f.label << " warning: " << w << "\n";
    return;
  }
  const bool lag = !r.vehicles.empty() && r.vehicles.front().actuator_lag;
  std::cout << fmt::format("{:<32} {:>24} {:>22}{} {:>9} {:>9}  {:<6} {:<6} {:<6}\n", "follower", "alpha [95% CI]",
                           "tau s [95% CI]", lag ? fmt::format(" {:>22}", "lag s [95% CI]") : "", "RMSE s m", "RMSE u",
                           "stable", "no-osc", "string");
  auto est = [](const Estimate& e) { return fmt::format("{:.5g} [{:.4g}, {:.4g}]", e.value, e.ci_low, e.ci_high); };
  for (const auto& f : r.vehicles) {
    std::cout << fmt::format("{:<32} {:>24} {:>22}{} {:>9.4f} {:>9.4f}  {:<6} {:<6} {:<6}\n", f.label, est(f.alpha),
                             est(f.tau), lag ? fmt::format(" {:>22}", est(*f.actuator_lag)) : "", f.rmse_spacing_m,
                             f.rmse_speed_mps, yes(f.locally_stable), yes(f.non_oscillatory), yes(f.string_stable));
    for (const auto& w : f.warnings) std::cout << "    warning: " << w << "\n";
  }
  for (const auto& w : r.warnings) std::cout << "warning: " << w << "\n";
  print_law_comparison(r);
  std::cout
      << "\nIntervals: the Jacobian's sandwich covariance (batch means) plus the observed leader's noise, Student t ("
      << kCalibrationCiMethod
      << "); regimes: the linear analysis at each follower's observed mean speed and spacing, taken as an "
         "equilibrium.\n";
  const std::size_t shown = std::min<std::size_t>(r.skipped.size(), 10);
  for (std::size_t k = 0; k < shown; ++k)
    std::cout << "skipped " << r.skipped[k].label << ": " << r.skipped[k].reason << "\n";
  if (r.skipped.size() > shown) std::cout << "(and " << r.skipped.size() - shown << " more skipped: see --json)\n";
}

// calibrate --law: each follower's laws side by side, the best (least BIC) marked.
void print_law_comparison(const CalibrationResult& r) {
  if (r.vehicles.empty() || r.vehicles.front().laws.empty()) return;
  std::cout << fmt::format(
      "\nLaws compared (AIC and BIC: n log(RSS/n) + 2k and + k log n; k counts tau and the "
      "two offsets of the initial state):\n");
  std::cout << fmt::format("{:<24} {:<6} {:>10} {:>8} {:>12} {:>12} {:>3}  {}\n", "follower", "law", "RMSE s m",
                           "NRMSE", "AIC", "BIC", "k", "parameters [95% CI]");
  for (const auto& f : r.vehicles)
    for (const auto& c : f.laws) {
      std::string ps;
      for (std::size_t k = 0; k < c.keys.size(); ++k)
        ps += fmt::format("{}{} = {:.4g} [{:.3g}, {:.3g}]", k ? ", " : "", c.keys[k], c.values[k].value,
                          c.values[k].ci_low, c.values[k].ci_high);
      std::cout << fmt::format("{:<24} {:<6} {:>10.4f} {:>8.4f} {:>12.1f} {:>12.1f} {:>3}  {}{}\n", f.label, c.law,
                               c.rmse_spacing_m, c.nrmse_spacing, c.aic, c.bic, c.fitted_numbers, ps,
                               c.law == f.best_law ? "  <- best" : "");
      for (const auto& w : c.warnings)
        if (c.law != "ghr") std::cout << "    " << c.law << " warning: " << w << "\n";
    }
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}
}  // namespace

void register_calibrate(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("calibrate", kCalibrateSummary);
  struct Args {
    std::string data, format = "auto", fit = "alpha,tau", law, out;
    double m = 2.0, l = 1.0, tau_max = 3.0;
    unsigned threads = 0;
    bool json = false, quiet = false, force = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("DATA", a->data, "The trajectories (CSV)")->required();
  cmd->add_option("--format", a->format, "ccfm | ngsim | pairs (default: detected from the header)");
  cmd->add_option("--m", a->m, "The speed exponent m (default 2; the starting value if --fit names m)");
  cmd->add_option("--l", a->l, "The spacing exponent l (default 1; the starting value if --fit names l)");
  cmd->add_option("--fit", a->fit, "What to fit: alpha,tau[,actuator_lag][,m][,l] (default alpha,tau)");
  cmd->add_option("--law", a->law,
                  "Fit and compare these laws, e.g. ghr,idm,acc (ghr, acc, ovm, fvdm, idm): each one's parameters, "
                  "RMSE, AIC and BIC, the best by BIC");
  cmd->add_option("--tau-max", a->tau_max,
                  "The largest tau considered, s (default 3; the record's first tau-max s "
                  "serve as history)");
  cmd->add_option("--threads", a->threads, "Worker threads (default: every core)");
  cmd->add_option("--out", a->out, "Directory for calibration.json, fitted.toml, fit.csv and calibration.png");
  cmd->add_flag("--json", a->json, "Print calibration.json to stdout");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress on stderr");
  cmd->add_flag("--force", a->force, "Run even when the estimated time or memory exceeds this machine's");
  cmd->footer(
      "Each follower is replayed behind its observed leader (the leader's trajectory as the input, the follower's\n"
      "observed past as its history) and its numbers minimise the spacing RMSE, within bounds. Formats and keys:\n"
      "docs/commands/calibrate.md.");
  cmd->callback([a, &exit_code] {
    CalibrationOptions opt;
    opt.m = a->m;
    opt.l = a->l;
    opt.tau_max = a->tau_max;
    opt.threads = a->threads;
    const std::vector<std::string> fit = split_list(a->fit);
    opt.set_fit(fit);
    if (!a->law.empty()) opt.set_laws(split_list(a->law));
    const ObservedFormat format = parse_trajectory_format(a->format);
    opt.validate();
    const ObservedTrajectories data = read_observed(a->data, format);
    const StudyEstimate cost = estimate_calibration(data.pairs, opt);
    if (!a->force)
      check_study(fmt::format("calibrating {} follower{}", data.pairs.size(), data.pairs.size() == 1 ? "" : "s"), cost,
                  "cut the record into shorter windows or fewer followers, or fit fewer numbers (--fit), or lower "
                  "--tau-max",
                  "pass --force");
    // A long fit says how long up front: a single pair's fit reports no progress until it ends.
    if (!a->quiet && cost.seconds() > 10)
      std::cerr << fmt::format("calibrate: about {:.2g} s for {} follower{} (a guide, within ~3x)\n", cost.seconds(),
                               data.pairs.size(), data.pairs.size() == 1 ? "" : "s");
    std::optional<OutputSet> out;
    if (!a->out.empty()) out.emplace(a->out);
    const std::atomic<bool>& interrupted = catch_interrupts();
    opt.cancel = &interrupted;
    const auto start = std::chrono::steady_clock::now();
    auto last = start;
    CalibrationResult r = calibrate(data.pairs, opt, [&](std::size_t done, std::size_t total) {
      const auto now = std::chrono::steady_clock::now();
      if (!a->quiet && now - last > std::chrono::seconds(2)) {
        last = now;
        std::cerr << fmt::format("calibrate: {}/{} followers\n", done, total);
      }
    });
    release_interrupts();
    if (interrupted.load()) {
      std::cerr << "ccfm: calibrate interrupted; nothing written\n";
      exit_code = 130;
      return;
    }
    r.skipped.insert(r.skipped.begin(), data.skipped.begin(), data.skipped.end());
    const nlohmann::json doc = calibration_json(r, {echo(a->data, 200), data.format, fit});
    if (out) {
      AtomicFile json_file(out->dir() / "calibration.json"), csv_file(out->dir() / "fit.csv");
      json_file.write(doc.dump(2) + "\n");
      csv_file.write(calibration_fit_csv(r));
      out->add(json_file);
      out->add(csv_file);
      std::optional<AtomicFile> toml_file, table_file;
      std::optional<FittedScenario> fitted;
      if (!r.vehicles.empty()) try {
          fitted = fitted_scenario(r, data.pairs, "leader_speed.csv");
        } catch (const InputError& e) {  // the fit stands; only the scenario cannot be written
          std::cerr << "ccfm: warning: " << e.what() << "; fitted.toml not written\n";
        }
      if (fitted) {
        const FittedScenario& fs = *fitted;
        toml_file.emplace(out->dir() / "fitted.toml");
        table_file.emplace(out->dir() / "leader_speed.csv");
        toml_file->write(fs.toml);
        table_file->write(fs.leader_table_csv);
        out->add(*toml_file);
        out->add(*table_file);
      } else {
        out->remove_stale("fitted.toml");
        out->remove_stale("leader_speed.csv");
      }
      out->commit();
    }
    if (a->json)
      std::cout << doc.dump(2) << "\n";
    else
      print_calibration(a->data, r);
    exit_code = r.vehicles.empty() ? kUsage : kOk;
    if (r.vehicles.empty()) {
      // The reasons in the message itself (the table above, or the JSON, may not be read).
      std::string why;
      for (std::size_t k = 0; k < r.skipped.size() && k < 3; ++k)
        why += (k ? "; " : ": ") + r.skipped[k].label + ": " + r.skipped[k].reason;
      if (r.skipped.size() > 3) why += fmt::format("; and {} more", r.skipped.size() - 3);
      if (r.skipped.empty())
        why =
            ": the record holds no leader-follower pair (each follower needs the vehicle ahead of it, in the same "
            "record and at the same times)";
      std::cerr << "ccfm: error: no follower could be fitted" << why << "\n";
    }
    if (out && !r.vehicles.empty())
      if (const int rc = run_python({"plot-calibration", out->dir().string()}); rc != 0)
        std::cerr << "ccfm: warning: calibration.png not drawn (python3 -m ccfm plot-calibration exited " << rc
                  << "); calibration.json, fit.csv and fitted.toml are complete\n";
  });
}

}  // namespace ccfm::cli
