// ccfm simulate: integrate the nonlinear platoon and write trajectory.csv and summary.json.
#include <chrono>
#include <filesystem>
#include <future>
#include <iostream>
#include <limits>

#include <fmt/format.h>

#include "ccfm/core/error.hpp"
#include "ccfm/io/report.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/plausibility.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/sim/simulate.hpp"
#ifndef CCFM_CLI_LIGHT
#include "ccfm/io/trajectory_netcdf.hpp"
#endif
#include "common.hpp"
#include "full_binary.hpp"
#include "python_runner.hpp"

namespace ccfm::cli {

namespace {
// The ring's jam over the final window; nothing about traffic when the model broke down.
void print_ring_metrics(const RingMetrics& m, const SimulationResult& r) {
  if (r.stop.cause != StopCause::Completed) {
    std::cout << "Ring: the run stopped before its end; no jam metrics (see the message below).\n";
    return;
  }
  std::size_t stops = 0, cars_stopping = 0;
  for (const auto& c : m.cars) {
    stops += c.stops;
    cars_stopping += c.stops > 0;
  }
  std::cout << fmt::format("Ring, over the final window from t = {:g} s: ", m.window_start);
  if (!m.jam) {
    std::cout << fmt::format("no jam (every speed within {:.3g} m/s of the others).\n", 2 * m.speed_amplitude);
    return;
  }
  std::cout << fmt::format(
      "a jam: speeds swing by +-{:.3g} m/s and spacings by +-{:.3g} m; {} stops by {} of {} cars (speed < {:g} "
      "m/s); the jam travels at {} (road frame, from the slowest car's position).\n",
      m.speed_amplitude, m.spacing_amplitude, stops, cars_stopping, m.cars.size(), RingMetrics::kStopSpeed,
      m.wave_speed ? fmt::format("{:.3g} m/s ({:.3g} km/h)", *m.wave_speed, *m.wave_speed * 3.6) : std::string("-"));
}
}  // namespace

namespace {

// Progress on stderr, at most every 2 s of wall time, only once a run has taken 2 s.
// The clock is read every `stride` steps, chosen so that a check covers about
// 1e5 vehicle-steps: often enough for a million followers, cheap for one.
class Progress : public BlockObserver {
 public:
  Progress(double duration, std::size_t vehicles, bool quiet)
      : duration_(duration),
        quiet_(quiet),
        stride_(std::max<std::size_t>(1, 100000 / std::max<std::size_t>(1, vehicles))),
        start_(clock::now()),
        last_(start_) {}
  void step(const StepData& s) override {
    if (++calls_ % stride_ == 0) report(s.t1);
  }
  bool takes_two_open_blocks() const override { return true; }  // a block's end kept by its parity
  void begin_block(const BlockInfo& b) override { block_end_[b.block % 2] = b.t[b.steps]; }
  void commit_block() override { report(block_end_[committed_++ % 2]); }  // the committing thread only
  double seconds() const { return std::chrono::duration<double>(clock::now() - start_).count(); }

 private:
  void report(double t) {
    if (quiet_) return;
    const auto now = clock::now();
    if (now - last_ < std::chrono::seconds(2)) return;
    last_ = now;
    std::cerr << fmt::format("simulate: {:5.1f}%  t = {:.6g} / {:.6g} s  ({:.1f} s elapsed)\n", 100 * t / duration_, t,
                             duration_, seconds());
  }
  using clock = std::chrono::steady_clock;
  double duration_;
  bool quiet_;
  std::size_t stride_;
  clock::time_point start_, last_;
  std::size_t calls_ = 0;
  double block_end_[2] = {0.0, 0.0};
  std::size_t committed_ = 0;
};

int exit_code_for(StopCause c) {
  switch (c) {
    case StopCause::Completed: return kOk;
    case StopCause::Collision: return kCollision;
    case StopCause::NegativeSpeed: return kNegativeSpeed;
    case StopCause::NonFinite: return kNonFinite;
    case StopCause::Interrupted: return 130;
  }
  return kInternal;
}

}  // namespace

void register_simulate(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("simulate", "Simulate the nonlinear platoon (delay differential equations)");
  struct Args {
    ScenarioArgs scenario;
    std::string out, format;
    bool json = false, quiet = false, no_trajectory = false, force = false, all = false, plot = false;
    unsigned threads = 1;
  };
  auto a = std::make_shared<Args>();
  a->scenario.add_to(*cmd);
  cmd->add_option("--out", a->out, "Output directory for trajectory.csv (or .nc) and summary.json")->required();
  cmd->add_option("--format", a->format,
                  "Trajectory file: csv (trajectory.csv, the default) or netcdf (trajectory.nc, NetCDF4); the same "
                  "as --set simulation.output=FORMAT")
      ->check(CLI::IsMember({"csv", "netcdf"}));
  cmd->add_flag("--json", a->json, "Print summary.json to stdout");
  cmd->add_flag("--quiet,-q", a->quiet, "No progress on stderr");
  cmd->add_flag("--no-trajectory", a->no_trajectory, "Write only summary.json (an earlier trajectory file is removed)");
  cmd->add_flag("--all", a->all, "Print every row of a long platoon (default: the first and last ones)");
  cmd->add_flag("--plot", a->plot,
                "Also draw simulation.png/.svg into --out: the time-space diagram, speeds, headways and the relative "
                "speeds of the first and the critical vehicle (a stop marked)");
  cmd->add_flag("--force", a->force, "Run even when the estimated time, memory or disk exceeds this machine's");
  cmd->add_option("--threads", a->threads,
                  "Threads on the one platoon: 2 runs its front and rear halves in a pipeline (euler, or rk4 with "
                  "every tau > 0, and at least 512 vehicles; otherwise one); the same numbers bit for bit")
      ->check(CLI::Range(1u, 2u));
  cmd->footer(
      "Exit codes: 0 completed; 2 invalid input (or a run too large for the machine); 3 collision (a headway reached\n"
      "zero); 4 a speed went negative where u^m is undefined; 5 a value stopped being finite; 130 interrupted\n"
      "(nothing written).");
  cmd->callback([a, &exit_code] {
    if (!a->format.empty()) a->scenario.sets.push_back("simulation.output=" + a->format);  // recorded as an override
    if (a->plot && a->no_trajectory)
      throw InputError("--plot draws the trajectory: it cannot be drawn with --no-trajectory");
    const Scenario s = a->scenario.load_quietly();
    if (kLight && !a->no_trajectory && s.simulation.output == TrajectoryFormat::NetCdf) {
      exit_code = run_full(remembered_argv(), "a NetCDF trajectory");  // which reads the scenario again
      return;
    }
    a->scenario.note_uncertain(s);
    validate_scenario_simulation(s);
    const auto warnings = simulation_warnings(s);
    // Refused before --out is made: a refused run leaves nothing behind.
    if (!a->force)
      check_resources(s, estimate_resources(s),
                      {available_memory_bytes(),
                       a->no_trajectory ? std::numeric_limits<double>::infinity() : free_disk_bytes(a->out)},
                      false, !a->no_trajectory);
    OutputSet out(a->out);
    for (const auto& w : warnings) std::cerr << "ccfm: warning: " << w << "\n";

    const std::atomic<bool>& interrupted = catch_interrupts();
    MetricsObserver metrics(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
    Progress progress(s.simulation.duration, s.platoon.size(), a->quiet);
    const bool netcdf = s.simulation.output == TrajectoryFormat::NetCdf;
    std::unique_ptr<TrajectoryWriter> trajectory;
#ifndef CCFM_CLI_LIGHT
    if (!a->no_trajectory && netcdf)
      trajectory = std::make_unique<TrajectoryNetcdfWriter>(out.dir() / "trajectory.nc", s.simulation.sample_every,
                                                            s.platoon.size() + 1, provenance_attributes(s));
    else
#endif
        if (!a->no_trajectory)
      // On one thread the run leaves a core free: the CSV is formatted there, behind the stepping.
      trajectory = std::make_unique<TrajectoryCsvWriter>(out.dir() / "trajectory.csv", s.simulation.sample_every,
                                                         a->threads == 1);
    PlausibilityObserver plausible(s.platoon.size());
    std::vector<Observer*> obs{&metrics, &progress, &plausible};
    std::optional<RingMetricsObserver> ring;
    if (s.road.ring()) {
      ring.emplace(s.platoon.size(), s.road.length, s.simulation.duration, s.simulation.window);
      obs.push_back(&*ring);
    }
    if (trajectory) obs.push_back(trajectory.get());
    ObserverList all(obs);
    // What summary.json says of the scenario alone, on a core the run leaves free.
    auto preamble = std::async(std::launch::async, [&s] { return summary_preamble(s); });
    const SimulationResult r = simulate(s, all, &interrupted, Engine::Auto, a->threads);
    if (r.stop.cause == StopCause::Interrupted) {
      std::cerr << "ccfm: interrupted at t = " << r.final_time << " s; nothing written\n";
      exit_code = 130;
      return;  // the AtomicFile destructor removes the temporary file
    }
    if (trajectory) trajectory->start_flush();
    const std::vector<PlausibilityFlag> flags = plausible.result();
    for (const auto& f : flags) std::cerr << "ccfm: warning: " << f.message << "\n";
    const std::string summary = summary_text(s, preamble.get(), r, metrics.result(), warnings, progress.seconds(),
                                             flags, ring ? &ring->result() : nullptr);
    AtomicFile summary_file(out.dir() / "summary.json");
    summary_file.write(summary);
    summary_file.finish();  // its sync while the trajectory's goes on, on the writer's thread
    // The directory holds this run's files only: the other format's trajectory of an earlier run goes.
    if (trajectory) {
      trajectory->flush();
      out.add(trajectory->file());
    }
    if (!trajectory || netcdf) out.remove_stale("trajectory.csv");
    if (!trajectory || !netcdf) out.remove_stale("trajectory.nc");
    out.add(summary_file);
    // The last point a signal is honoured: up to here it publishes nothing (130).
    // The commit itself is a few renames; a signal during it is reported, with
    // the files it published whole (exit 0, see docs/ranges.md).
    if (interrupted.load()) {
      std::cerr << "ccfm: interrupted before the files were published; nothing written\n";
      exit_code = 130;
      return;
    }
    out.commit();
    release_interrupts();
    if (interrupted.load())
      std::cerr << "ccfm: interrupted while the files were being published; they were written whole\n";
    const std::filesystem::path dir = out.dir();
    if (a->json) {
      std::cout << summary;
    } else {
      std::cout << fmt::format("ccfm simulate: {} ({}, method {}, step {} s, {} steps, {:.2f} s wall)\n", s.source,
                               plural(s.platoon.size(), "follower"), to_string(s.simulation.method), s.simulation.step,
                               r.steps, progress.seconds());
      std::cout << fmt::format("{:>4} {:>12} {:>14} {:>16} {:>12} {:>12}\n", "veh", "settle[s]", "peak|v|[m/s]",
                               "window amp[m/s]", "headway[m]", "min hw[m]");
      const std::size_t n = metrics.result().vehicles.size();
      for (const auto& v : metrics.result().vehicles) {
        if (!row_shown(v.index, n, a->all)) {
          if (v.index == 11)
            std::cout << fmt::format("{:>4}  ... {} rows not shown (--all shows every row)\n", "", n - 13);
          continue;
        }
        // A vehicle that never left the band was never disturbed: no settling time, not 0.
        const std::string settle = !v.settling_time          ? "never"
                                   : *v.settling_time == 0.0 ? "-"
                                                             : fmt::format("{:.4g}", *v.settling_time);
        std::cout << fmt::format(
            "{:>4} {:>12} {:>14.6g} {:>16} {:>12.6g} {:>12.6g}\n", v.index, settle, v.peak_relative_speed,
            v.window_amplitude ? fmt::format("{:.4g}", *v.window_amplitude) : "-", v.final_headway, v.min_headway);
      }
      std::cout
          << "(settle: the last time |relative speed| > epsilon; '-' never left the band, 'never' still outside.)\n";
      if (ring) print_ring_metrics(ring->result(), r);
      const auto& te = metrics.result().platoon_settling_time;
      std::cout << fmt::format("Platoon settling time T_e (|v_i| <= {} m/s): {}\n", s.simulation.epsilon,
                               te ? fmt::format("{:.4g} s", *te) : "not settled");
      std::cout << "Wrote " << (trajectory ? trajectory->file().target().string() + " and " : "")
                << (dir / "summary.json").string() << "\n";
    }
    if (r.stop.cause != StopCause::Completed) std::cerr << "ccfm: simulation stopped: " << r.stop.message << "\n";
    exit_code = exit_code_for(r.stop.cause);
    // The figure from the files just written, by the Python package: the files are
    // the results, and a figure that cannot be drawn is a warning.
    if (a->plot)
      if (const int rc = run_python({"plot-simulation", dir.string()}); rc != 0)
        std::cerr << "ccfm: warning: simulation.png not drawn (python3 -m ccfm plot-simulation exited " << rc
                  << "); the trajectory and summary.json are complete\n";
  });
}

}  // namespace ccfm::cli
