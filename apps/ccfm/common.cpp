#include "common.hpp"

#include <charconv>
#include <cmath>
#include <csignal>

#include "ccfm/core/error.hpp"
#include "ccfm/sim/output.hpp"
#include "python_runner.hpp"

namespace ccfm::cli {

void ScenarioArgs::add_to(CLI::App& app) {
  app.add_option("scenario", path, "Scenario file (TOML); the embedded default when omitted");
  app.add_option("--set", sets, "Override a scenario value, KEY=VALUE (e.g. vehicle.3.tau=0.5, l=1.05)")->take_all();
}

Scenario ScenarioArgs::load_quietly() const {
  std::vector<Override> overrides;
  for (const auto& s : sets) overrides.push_back(Override::parse(s));
  return path.empty() ? default_scenario(overrides) : load_scenario(path, overrides);
}

void ScenarioArgs::note_uncertain(const Scenario& s) const {
  if (!s.uncertain.empty() && !uses_ranges)
    std::cerr << "ccfm: note: " << s.uncertain.size()
              << " uncertain number(s) (intervals or distributions) take their nominal values here (interval "
                 "midpoint, distribution median); `ccfm robust` uses their ranges\n";
}

Scenario ScenarioArgs::load_open_road(const std::string& command) const {
  Scenario s = load();
  if (s.road.ring())
    throw ValidationError("road.kind", "\"ring\"",
                          "must be \"open\" for " + command +
                              ", which knows open platoons only so far; on a ring, `ccfm analyze` gives the closed "
                              "loop's stability and `ccfm simulate` its jam");
  return s;
}

Scenario ScenarioArgs::load() const {
  Scenario s = load_quietly();
  note_uncertain(s);
  return s;
}

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt_signal(int) { g_interrupted.store(true); }
}  // namespace

const std::atomic<bool>& catch_interrupts() {
  std::signal(SIGINT, on_interrupt_signal);
  std::signal(SIGTERM, on_interrupt_signal);
  return g_interrupted;
}

void release_interrupts() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

std::int64_t integer_option(const std::string& flag, const std::string& text, std::int64_t lo, std::int64_t hi) {
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || v < lo || v > hi)
    throw InputError(flag + " " + echo(text) + ": must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

void write_report(const std::string& dir, const std::string& name, const nlohmann::json& doc, bool plot) {
  OutputSet out(dir);
  AtomicFile file(out.dir() / (name + ".json"));
  file.write(doc.dump(2) + "\n");
  out.add(file);
  out.commit();
  if (plot)
    if (const int rc = run_python({"plot-" + name, out.dir().string()}); rc != 0)
      std::cerr << "ccfm: warning: " << name << ".png not drawn (python3 -m ccfm plot-" << name << " exited " << rc
                << "); " << name << ".json is complete\n";
}

}  // namespace ccfm::cli
