// The report layer: documents say what the computations found, in the stated
// forms (null for what does not apply, provenance that recomputes the result).
#include "ccfm/io/report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/equilibrium.hpp"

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

// summary_text writes the vehicles without building their objects: it must be,
// byte for byte, nlohmann's own dump of summary_json (the independent rendering),
// over numbers that take each of its number forms (exponents, -0, integers held as
// doubles, the shortest round trip of 17 digits), nulls and a stopped run.
TEST(Report, SummaryTextIsTheDumpOfSummaryJson) {
  // m = 0 has invariant final headways (numbers); the default, m = 2, none (nulls).
  const Scenario with_invariant = default_scenario({{"m", "0"}}), without = default_scenario();
  ASSERT_TRUE(invariant_final_headways(with_invariant)[0].has_value());
  const std::vector<double> values = {std::numeric_limits<double>::quiet_NaN(),
                                      -std::numeric_limits<double>::infinity(),
                                      0.0,
                                      -0.0,
                                      1.0,
                                      -20.0,
                                      0.1,
                                      1.0 / 3.0,
                                      1e-300,
                                      -2.5e300,
                                      123456789012345678.0,
                                      5e-324,
                                      std::numeric_limits<double>::max(),
                                      19.334317163869372,
                                      1e21,
                                      1e-7};
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Scenario& s = trial % 5 ? with_invariant : without;
    RunMetrics m;
    auto pick = [&] {
      const double v = values[rng() % values.size()];
      return rng() % 3 == 0 ? v * std::ldexp(1.0 + static_cast<double>(rng() % 1000) / 997.0, -10) : v;
    };
    for (std::size_t i = 1; i <= s.platoon.size(); ++i) {
      VehicleMetrics v{i, std::nullopt, pick(), std::nullopt, pick(), pick(), pick(), pick()};
      if (rng() % 2) v.settling_time = pick();
      if (rng() % 2) v.window_amplitude = rng() % 4 ? pick() : std::numeric_limits<double>::quiet_NaN();
      m.vehicles.push_back(v);
    }
    if (trial % 2) m.platoon_settling_time = pick();
    SimulationResult r;
    r.final_time = pick();
    r.steps = rng() % 100000;
    if (trial % 3 == 0) r.stop = {StopCause::Collision, 12.5, 2, "t = 12.5 s, vehicle 2: headway reached zero"};
    const std::vector<std::string> warnings = trial % 4 ? std::vector<std::string>{} : std::vector<std::string>{"w"};
    EXPECT_EQ(summary_text(s, summary_preamble(s), r, m, warnings, 0.25),
              summary_json(s, r, m, warnings, 0.25).dump(2) + "\n")
        << "trial " << trial;
  }
  RunMetrics none;  // no vehicles: the empty array as nlohmann writes it
  EXPECT_EQ(summary_text(without, summary_preamble(without), {}, none, {}, 0.0),
            summary_json(without, {}, none, {}, 0.0).dump(2) + "\n");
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
