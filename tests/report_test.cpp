// The report layer: documents say what the computations found, in the stated
// forms (null for what does not apply, provenance that recomputes the result).
#include "ccfm/report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "ccfm/scenario.hpp"

using namespace ccfm;

TEST(Report, MissingAndNonFiniteNumbersAreNull) {
  using Opt = std::optional<double>;
  EXPECT_TRUE(to_json(Opt{}).is_null());
  EXPECT_TRUE(to_json(Opt{std::numeric_limits<double>::quiet_NaN()}).is_null());
  EXPECT_TRUE(to_json(Opt{std::numeric_limits<double>::infinity()}).is_null());
  EXPECT_EQ(to_json(Opt{2.5}).get<double>(), 2.5);
  EXPECT_EQ(to_json(std::complex<double>(1, -2))["im"].get<double>(), -2.0);
}

TEST(Report, ProvenanceRecomputesTheSameResult) {
  const Scenario s = default_scenario({{"vehicle.3.tau", "0.45"}, {"l", "1.05"}});
  const nlohmann::json p = provenance_json(s);
  EXPECT_EQ(p["overrides"].size(), 2u);
  const Scenario again = parse_scenario(p["scenario"].get<std::string>(), "<provenance>");
  EXPECT_EQ(linear_json(analyze_linear(again.platoon, again.leader.final_speed())),
            linear_json(analyze_linear(s.platoon, s.leader.final_speed())));
}

TEST(Report, BifurcationCsvHasOneRowPerPointAndEmptyCellsForWhatDoesNotApply) {
  BifurcationPoint a;
  a.kappa = 0.99;
  a.peak_relative_speed = 0.001;
  a.window_amplitude = 0.0;
  a.settled = true;
  a.duration = 60;
  BifurcationPoint b = a;
  b.kappa = 1.01;
  b.window_amplitude.reset();
  b.predicted_peak = 0.2;
  b.critical_peaks = {{2, 0.3}, {3, 0.5}};
  const std::string csv = bifurcation_csv({a, b});
  std::istringstream in(csv);
  std::string header, r1, r2, extra;
  std::getline(in, header);
  std::getline(in, r1);
  std::getline(in, r2);
  EXPECT_FALSE(std::getline(in, extra));
  EXPECT_EQ(header.rfind("kappa,peak_relative_speed_mps,window_amplitude_mps,", 0), 0u);
  EXPECT_EQ(r1, "0.99,0.001,0,0,0,1,completed,,,,,,60");
  // The largest of the critical vehicles' peaks and whose it is.
  EXPECT_EQ(r2, "1.01,0.001,,0,0,1,completed,,0.2,,0.5,3,60");
  const nlohmann::json j = bifurcation_point_json(b);
  EXPECT_TRUE(j["window_amplitude"].is_null());
}
