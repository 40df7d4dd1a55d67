// ccfm's "euler" method is the paper's scheme exactly: the same checksum as the
// numpy baseline in ../shared/baselines on the same platoon, to 1e-9 relative.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <string>

#include "../bench/baseline_platoon.hpp"
#include "ccfm/sim/simulate.hpp"

namespace {

std::string baseline_script() {
  const char* env = std::getenv("CCFM_SHARED_DIR");
  const std::filesystem::path dir = env ? env : CCFM_SHARED_DIR;
  return (dir / "baselines" / "ccfm_euler.py").string();
}
}  // namespace

TEST(Baseline, EulerChecksumMatchesTheNumpyBaseline) {
  const std::string script = baseline_script();
  if (!std::filesystem::exists(script)) GTEST_SKIP() << "baseline not found: " << script;
  const std::string cmd = "/usr/bin/python3 " + script + " 60 20 0.01 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << out;
  const auto pos = out.find("checksum=");
  ASSERT_NE(pos, std::string::npos) << out;
  const double theirs = std::stod(out.substr(pos + 9));

  ccfm::NullObserver obs;
  const ccfm::SimulationResult r = ccfm::simulate(ccfm::bench::baseline_scenario(60, 20, 0.01, "euler"), obs);
  const double ours = std::accumulate(r.final_speed.begin(), r.final_speed.end(), 0.0);
  EXPECT_EQ(r.steps, 2000u);
  EXPECT_NEAR(ours, theirs, 1e-9 * std::abs(theirs)) << out;
}
