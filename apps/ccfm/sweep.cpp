// ccfm sweep: parameter studies over a grid of scenario keys, on every core,
// and across machines when started by mpirun (apps/ccfm/mpi_executor.cpp).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/studies/parameter_sweep.hpp"
#include "common.hpp"
#include "mpi_executor.hpp"
#include "python_runner.hpp"

namespace ccfm::cli {

void register_sweep(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "sweep", "Parameter study: the analysis (and with --simulate a simulation) at every point of a grid of keys");
  struct Args {
    ScenarioArgs scenario;
    std::vector<std::string> vary, log;
    bool simulate = false, json = false, plot = false, quiet = false, force = false;
    unsigned threads = 0;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  a->scenario.add_to(*cmd);
  cmd->add_option("--vary", a->vary, "KEY=FROM:TO:COUNT or KEY=V1,V2,... (repeat for a grid; KEY as --set takes it)")
      ->required()
      ->take_all();
  cmd->add_option("--log", a->log, "Space this axis (a --vary KEY) geometrically")->take_all();
  cmd->add_flag("--simulate", a->simulate,
                "Also simulate each point (its [simulation]) and summarise the critical "
                "vehicle");
  cmd->add_option("--threads", a->threads, "Worker threads per process (default: every core)");
  cmd->add_option("--out", a->out, "Directory for sweep.csv and sweep.json (and sweep.png with --plot)");
  cmd->add_flag("--json", a->json, "Print sweep.json to stdout (default: sweep.csv)");
  cmd->add_flag("--plot", a->plot, "Draw the study into --out (a line plot for one axis, a regime map for two)");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress on stderr");
  cmd->add_flag("--force", a->force, "Run even when the estimated time or memory of the study exceeds this machine's");
  cmd->footer(
      "Points run in grid order, the last --vary varying fastest; a point the model refuses is a row with\n"
      "status = invalid and the message. Under mpirun (Open MPI) the points are shared among the ranks with\n"
      "dynamic load balancing and rank 0 writes files identical to a single process's. Columns: "
      "docs/commands/sweep.md.");
  cmd->callback([a, &exit_code] {
    const Scenario s = a->scenario.load();
    std::vector<SweepAxis> axes;
    for (const auto& v : a->vary) {
      const std::string key = v.substr(0, v.find('='));
      const bool log = std::find(a->log.begin(), a->log.end(), key) != a->log.end();
      axes.push_back(parse_sweep_axis(v, log));
    }
    for (const auto& k : a->log)
      if (std::none_of(axes.begin(), axes.end(), [&](const SweepAxis& x) { return x.key == k; }))
        throw InputError("--log " + k + ": not a --vary key");
    for (std::size_t i = 0; i < axes.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (axes[i].key == axes[j].key) throw InputError("--vary " + axes[i].key + ": given twice");
    if (a->plot && a->out.empty()) throw InputError("--plot needs --out (the figure is written there)");
    const SweepOptions opt{a->simulate};
    const std::size_t n = sweep_size(axes);
    // Relative paths in a point's values (a table leader's file) are the scenario file's.
    std::filesystem::path base_dir =
        a->scenario.path.empty() ? std::filesystem::path(".") : std::filesystem::path(a->scenario.path).parent_path();
    if (base_dir.empty()) base_dir = ".";
    const StudyCase study = study_case(s, base_dir);
    check_sweep_keys(study, axes);
    if (!a->force)
      check_study(fmt::format("the sweep's {} point{}{}", n, n == 1 ? "" : "s", a->simulate ? " with --simulate" : ""),
                  estimate_sweep(study, axes, opt, study_workers(a->threads)),
                  "use fewer points, or shorten simulation.duration / lengthen simulation.step", "pass --force");
    std::unique_ptr<PointExecutor> executor = make_executor(a->threads);
    // The output directory is checked and locked before the points run, by the process that writes.
    std::optional<OutputSet> out;
    if (!a->out.empty() && executor->reports()) out.emplace(a->out);
    const auto start = std::chrono::steady_clock::now();
    auto last = start;
    const auto results = run_sweep(study, axes, opt, *executor, [&](std::size_t done, std::size_t total) {
      const auto now = std::chrono::steady_clock::now();
      if (a->quiet || !executor->reports()) return;
      if (done == total ? now - start > std::chrono::seconds(2) : now - last > std::chrono::seconds(2)) {
        last = now;
        std::cerr << fmt::format("sweep: {}/{} points\n", done, total);
      }
    });
    if (!executor->reports()) {
      exit_code = kOk;
      return;
    }
    const std::string csv = sweep_csv(axes, opt, results);
    const std::string doc = sweep_json(s, axes, opt, results);
    if (out) {
      AtomicFile csv_file(out->dir() / "sweep.csv"), json_file(out->dir() / "sweep.json");
      csv_file.write(csv);
      json_file.write(doc);
      out->add(csv_file);
      out->add(json_file);
      out->commit();
    }
    std::size_t invalid = 0;
    for (const auto& r : results) invalid += r.status == "invalid";
    // With --out the files hold the table; stdout says where (it once printed every row again).
    if (a->json)
      std::cout << doc;
    else if (out)
      std::cout << fmt::format("Wrote {} and {} ({} point{}, {} invalid)\n", (out->dir() / "sweep.csv").string(),
                               (out->dir() / "sweep.json").string(), n, n == 1 ? "" : "s", invalid);
    else
      std::cout << csv;
    if (invalid && !a->quiet)
      std::cerr << fmt::format("ccfm: warning: {} of {} points are invalid (status = invalid; see their message)\n",
                               invalid, n);
    exit_code = kOk;
    if (a->plot) exit_code = run_python({"plot-sweep", out->dir().string()});
  });
}

}  // namespace ccfm::cli
