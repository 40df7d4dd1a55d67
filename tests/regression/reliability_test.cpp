// Reproducers of the defects an adversarial test found (issue "Reliability"):
// each input here once crashed, hung, gave an internal error or a misleading
// message. They stay here so that none comes back.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/resources.hpp"
#include "ccfm/sim/simulate.hpp"

using namespace ccfm;
namespace fs = std::filesystem;

namespace {
const std::string kB =
    "m = 2\nl = 1\n[leader]\nspeed = 10\n[[vehicle]]\nalpha = 0.7\ntau = 0.1051\nheadway = 20\n"
    "[simulation]\nduration = 5\n";
std::string error_of(const std::string& toml, const std::vector<Override>& o = {}) {
  try {
    parse_scenario(toml, "B.toml", o, CCFM_TEST_DATA_DIR "/tables");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}
std::string table(const std::string& file) {
  return "[leader]\nprofile = \"table\"\nfile = " + file + "\n[[vehicle]]\nalpha = 0.7\ntau = 0.1051\nheadway = 20\n";
}
bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
}  // namespace

TEST(Reliability, SpeedTablesThatAreNotTablesAreNamed) {
  // Once a segfault (the last speed of an empty table was read before validation).
  EXPECT_TRUE(has(error_of(table("\"/\"")), "is a directory")) << error_of(table("\"/\""));
  EXPECT_TRUE(has(error_of(table("\"header_only.csv\"")), "no data rows"));
  EXPECT_TRUE(has(error_of(table("\"empty.csv\"")), "is empty"));
  EXPECT_TRUE(has(error_of(table("\"/dev/zero\"")), "not a regular file"));
  EXPECT_TRUE(has(error_of(table("3")), "leader.file = 3: must be a string"));
  EXPECT_TRUE(has(error_of(table("\"\"")), "must not be empty"));
  EXPECT_TRUE(has(error_of(table("\"nan.csv\"")), "nan.csv:2: a value is not a finite number"));
  EXPECT_TRUE(has(error_of(table("\"overflow.csv\"")), "overflow.csv:2: a value is not a finite number"));
  // Binary content is escaped in the echo.
  EXPECT_TRUE(has(error_of(table("\"binary.csv\"")), "'\\x01\\x02\\xFF,3'")) << error_of(table("\"binary.csv\""));
  // A byte-order mark does not cost the first row: it is data, not a header.
  const Scenario s = parse_scenario(table("\"bom.csv\""), "B.toml", {}, CCFM_TEST_DATA_DIR "/tables");
  const auto& tab = std::get<SpeedTable>(s.leader.kind());
  ASSERT_EQ(tab.time.size(), 2u);
  EXPECT_EQ(tab.speed.front(), 10.0);
}

TEST(Reliability, PhysicalRangesKeepEveryOutputFinite) {
  EXPECT_TRUE(has(error_of(kB, {{"vehicle.1.tau", "1e308"}}), "must be 0 (no delay) or in [1e-06, 1000] s"));
  EXPECT_TRUE(has(error_of(kB, {{"l", "1e308"}}), "l = 1e+308: must be in [0, 10]"));
  EXPECT_TRUE(has(error_of(kB, {{"simulation.tolerance", "1e-320"}}), "must be in [1e-14, 1]"));
  EXPECT_TRUE(has(error_of(kB, {{"leader.profile", "sine"}, {"leader.amplitude", "1"}, {"leader.period", "1e-320"}}),
                  "leader.period = 1e-320: must be in [0.001, 1e+09]"));
  // The extremes of the ranges: every number of the boundary analysis is finite.
  for (const char* alpha : {"1e-6", "1e6"})
    for (const char* tau : {"1e-6", "1000"})
      for (const char* b : {"1e-3", "1e5"})
        for (const char* l : {"0", "10"}) {
          const Scenario s = parse_scenario(
              kB, "B.toml", {{"vehicle.1.alpha", alpha}, {"vehicle.1.tau", tau}, {"vehicle.1.headway", b}, {"l", l}});
          const BoundaryAnalysis r = analyze_boundary(s.platoon, s.leader.final_speed());
          EXPECT_TRUE(std::isfinite(r.kappa_cr) && std::isfinite(r.alpha_prime) && std::isfinite(r.c1.real()))
              << alpha << " " << tau << " " << b << " " << l;
        }
}

TEST(Reliability, NumbersTheParserCannotHoldAreNamed) {
  EXPECT_EQ(error_of(kB, {{"m", "1e999"}}), "--set: m = 1e999: out of range: larger than the largest double");
  EXPECT_TRUE(has(error_of(kB, {{"vehicle.1.tau", "1e-400"}}), "too small to represent"));
  std::string file = kB;
  file.replace(file.find("tau = 0.1051"), 12, "tau = 1e-400");
  EXPECT_EQ(error_of(file),
            "B.toml:7:7: vehicle.1.tau = 1e-400: too small to represent as a double (it would be read as 0)");
  // Signed, and two of them: the parser gets past both, and the first key read is named.
  file = kB;
  file.replace(file.find("tau = 0.1051"), 12, "tau = -2.5e-999");
  file.replace(file.find("m = "), 4, "m = 1e-4000\n#");
  EXPECT_EQ(error_of(file), "B.toml:1:5: m = 1e-4000: too small to represent as a double (it would be read as 0)");
  // Too large: out of range, as docs/ranges.md says (it once was a "TOML syntax error"), located.
  const std::string big = error_of(kB + "\nx = 1e999\n");
  EXPECT_TRUE(has(big, "1e999: out of range: larger than the largest double")) << big;
  EXPECT_EQ(big.rfind("B.toml:", 0), 0u) << big;
  EXPECT_FALSE(has(big, "syntax error")) << big;
}

TEST(Reliability, OverridesAreCheckedWhole) {
  EXPECT_TRUE(has(error_of(kB, {{"m.", "1"}}), "malformed key"));
  EXPECT_TRUE(has(error_of(kB, {{"m", "1\nl = 3"}}), "holds a line break"));
  EXPECT_TRUE(has(error_of(kB, {{"vehicle.1.count", "5"}}), "count belongs in the scenario file"));
  const Override o = Override::parse(" vehicle.1.tau = 0.5 ");
  EXPECT_EQ(o.key, "vehicle.1.tau");
  EXPECT_EQ(o.value, "0.5");
  // Switching the profile drops the old profile's keys (the default's `rate`).
  const Scenario s = default_scenario({{"leader.profile", "sine"}, {"leader.amplitude", "1"}, {"leader.period", "10"}});
  EXPECT_EQ(s.leader.name(), "sine");
}

TEST(Reliability, MessagesEchoUserTextBoundedAndReadable) {
  const std::string huge(10'000'000, 'k');
  const std::string e = error_of(huge + " = 1\n" + kB);
  EXPECT_LT(e.size(), 400u);
  EXPECT_TRUE(has(e, "(10000000 bytes in all)"));
  // The parser's workaround for toml++ 3.3 replaces some characters internally; the
  // echo shows what the user wrote.
  std::string file = kB;
  file.replace(file.find("speed = 10"), 10, "speed = 10\nprofile = \"const\xc3\xa4nt\"");
  EXPECT_TRUE(has(error_of(file), "leader.profile = \"const\xc3\xa4nt\"")) << error_of(file);
  EXPECT_EQ(echo("a\nb\x01\xff"), "a\\nb\\x01\\xFF");
  EXPECT_EQ(echo("caf\xc3\xa9"), "caf\xc3\xa9");
  // A misspelt required key is unknown, with the nearest allowed key.
  std::string typo = kB;
  typo.replace(typo.find("alpha"), 5, "alhpa");
  EXPECT_TRUE(has(error_of(typo), "vehicle.1.alhpa: unknown key in [[vehicle]] 1 (did you mean \"alpha\"?)"));
  EXPECT_TRUE(has(error_of(typo), "count"));
}

TEST(Reliability, ScenarioPathsThatAreNotFiles) {
  auto load_error = [](const std::string& p) {
    try {
      load_scenario(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_TRUE(has(load_error("/tmp"), "is a directory"));
  EXPECT_TRUE(has(load_error("/dev/zero"), "not a regular file"));
  EXPECT_TRUE(has(load_error("/nonexistent/x.toml"), "no such scenario file"));
}

TEST(Reliability, SimulationSettingsThatCannotRun) {
  auto sim_error = [](const std::vector<Override>& o) {
    try {
      validate_simulation(parse_scenario(kB, "B.toml", o));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  // Once a hang filling the disk.
  EXPECT_TRUE(has(sim_error({{"simulation.sample_every", "1e-320"}}), "must be >= simulation.step"));
  EXPECT_TRUE(has(sim_error({{"simulation.method", "euler"}, {"simulation.step", "0.3"}, {"simulation.duration", "1"}}),
                  "must divide simulation.duration"));
  EXPECT_TRUE(has(sim_error({{"vehicle.1.tau", "0"}, {"simulation.step", "6"}}), "must be <= simulation.duration"));
  EXPECT_EQ(sim_error({{"simulation.method", "euler"}, {"simulation.step", "0.25"}, {"simulation.duration", "1"}}),
            "(no error)");
  // A step longer than a delay under Euler is allowed, and warned about.
  const auto w =
      simulation_warnings(parse_scenario(kB, "B.toml", {{"simulation.method", "euler"}, {"simulation.step", "0.25"}}));
  EXPECT_TRUE(std::any_of(w.begin(), w.end(), [](auto& x) { return has(x, "rounds that delay"); }));
}

TEST(Reliability, RunsTooLargeForTheMachineAreRefusedBeforeStarting) {
  // Once bad_alloc after 27 s; once 1e14 vehicle-steps with no estimate.
  const Scenario tiny_step =
      parse_scenario(kB, "B.toml", {{"simulation.step", "1e-9"}, {"simulation.duration", "100"}});
  const ResourceEstimate e = estimate_resources(tiny_step);
  EXPECT_NEAR(e.steps, 1e11, 1e3);
  EXPECT_GT(e.history_bytes, 1e9);  // 1e8 rows back to tau
  const MachineLimits lim{available_memory_bytes(), 1e12};
  try {
    check_resources(tiny_step, e, lim, false, true);
    FAIL();
  } catch (const InputError& err) {
    EXPECT_TRUE(has(err.what(), "simulation.step")) << err.what();
    EXPECT_TRUE(has(err.what(), "--force"));
  }
  const Scenario big = parse_scenario(
      "[leader]\nspeed = 10\n[[vehicle]]\ncount = 1000000\nalpha = 0.7\ntau = 0.1\n"
      "headway = 20\n[simulation]\nduration = 1e6\n",
      "big.toml");
  EXPECT_THROW(check_resources(big, estimate_resources(big), lim, false, false), InputError);
  // A small run passes; a trajectory bigger than the disk does not.
  const Scenario b = parse_scenario(kB, "B.toml");
  EXPECT_NO_THROW(check_resources(b, estimate_resources(b), lim, true, true));
  EXPECT_THROW(check_resources(b, estimate_resources(b), {lim.memory_bytes, 100.0}, false, true), InputError);
}

TEST(Reliability, OutputFilesAreCommittedAsASet) {
  const fs::path dir = fs::temp_directory_path() / ("ccfm_outset_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    OutputSet out(dir);
    AtomicFile a(dir / "trajectory.csv"), b(dir / "summary.json");
    a.write("old csv");
    b.write("old summary");
    out.add(a);
    out.add(b);
    out.commit();
  }
  // A second writer is refused while the first holds the directory.
  {
    OutputSet first(dir);
    EXPECT_THROW(OutputSet second(dir), InputError);
  }
  // summary.json is a directory: nothing changes, no new file is left beside the old ones.
  fs::remove(dir / "summary.json");
  fs::create_directory(dir / "summary.json");
  {
    OutputSet out(dir);
    AtomicFile a(dir / "trajectory.csv"), b(dir / "summary.json");
    a.write("new csv");
    b.write("new summary");
    out.add(a);
    out.add(b);
    EXPECT_THROW(out.commit(), InputError);
  }
  std::ifstream in(dir / "trajectory.csv");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "old csv");
  std::size_t entries = 0;
  for ([[maybe_unused]] auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2u);  // trajectory.csv and the summary.json directory: no temporaries
  // A run without a trajectory removes the earlier one.
  fs::remove(dir / "summary.json");
  {
    OutputSet out(dir);
    AtomicFile b(dir / "summary.json");
    b.write("{}");
    out.add(b);
    out.remove_stale("trajectory.csv");
    out.commit();
  }
  EXPECT_FALSE(fs::exists(dir / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(dir / "summary.json"));
  // Two runs replacing both files: the second's files, and no previous file or temporary left beside them.
  for (const std::string run : {"2", "3"}) {
    OutputSet out(dir);
    AtomicFile a(dir / "trajectory.csv"), b(dir / "summary.json");
    a.write("csv " + run);
    b.write("summary " + run);
    out.add(a);
    out.add(b);
    out.commit();
  }
  auto read = [](const fs::path& p) {
    std::ifstream f(p);
    return std::string((std::istreambuf_iterator<char>(f)), {});
  };
  EXPECT_EQ(read(dir / "trajectory.csv"), "csv 3");
  EXPECT_EQ(read(dir / "summary.json"), "summary 3");
  entries = 0;
  for ([[maybe_unused]] auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2u);
  fs::remove_all(dir);
  EXPECT_THROW(OutputSet("/dev/null"), InputError);
}
