#pragma once
// The machine-readable reports (JSON), shared by the CLI's --json output, the
// files it writes, and the Python package. Keys are documented in docs/commands/.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ccfm/io/scenario.hpp"
#include "ccfm/linear/design.hpp"
#include "ccfm/linear/law_analysis.hpp"
#include "ccfm/linear/law_design.hpp"
#include "ccfm/linear/linear.hpp"
#include "ccfm/linear/ring_analysis.hpp"
#include "ccfm/nonlinear/boundary.hpp"
#include "ccfm/nonlinear/operating_range.hpp"
#include "ccfm/nonlinear/sweep.hpp"
#include "ccfm/sim/metrics.hpp"
#include "ccfm/sim/plausibility.hpp"
#include "ccfm/sim/ring_metrics.hpp"
#include "ccfm/sim/simulate.hpp"
#include "ccfm/studies/parameter_sweep.hpp"
#include "ccfm/studies/robust.hpp"

namespace ccfm {

nlohmann::json to_json(std::optional<double> x);  // null when absent or non-finite
nlohmann::json to_json(std::complex<double> z);   // {"re": .., "im": ..}

/// {"version", "scenario" (the resolved scenario as TOML: overrides applied, runs
/// of identical vehicles as `count`), "overrides" (the --set texts)}: what a result
/// was computed from, so that it can be computed again.
nlohmann::json provenance_json(const Scenario& s);
/// The same as (name, text) pairs for a binary file's global attributes
/// (trajectory.nc): Conventions, title, ccfm_version, source, scenario, overrides.
std::vector<std::pair<std::string, std::string>> provenance_attributes(const Scenario& s);

nlohmann::json vehicle_json(const VehicleLinear& v);
/// {"vehicles": [...], "platoon": {...}}: the `ccfm analyze --json` document.
nlohmann::json linear_json(const PlatoonLinear& r);
/// The same with `platoon.operating_range` (the verdicts over the leader's speeds).
nlohmann::json linear_json(const PlatoonLinear& r, const OperatingRange& range);
/// `platoon.operating_range` (its keys and units: docs/commands/analyze.md).
nlohmann::json operating_range_json(const OperatingRange& range);
/// `ccfm analyze --json` under a law other than GHR: each vehicle's law
/// parameters, equilibrium spacing, partials and verdicts (law_analysis.hpp);
/// the keys only GHR's closed forms give (kappa_cr, tau_cr, ...) are null.
nlohmann::json law_linear_json(const Platoon& p, const PlatoonLawLinear& r);
/// `analyze --json`'s "ring" on a ring road (ring_analysis.hpp): speed_mps,
/// spacing_m (per car), locally_stable, critical_mode, rightmost_root,
/// convergence_rate, omega, wave_speed_mps, method, neutral_roots.
nlohmann::json ring_json(const RingAnalysis& r);
/// `analyze --json` on a ring: adds "ring" and makes platoon.locally_stable the ring's verdict.
void add_ring(nlohmann::json& analysis, const RingAnalysis& r);
/// One row of `ccfm design --parameter` (law_design.hpp): vehicle, value, from,
/// to, the intervals [[a, b], ...] of each verdict, fastest, fastest_rate.
nlohmann::json parameter_design_json(const ParameterDesign& r);
nlohmann::json boundary_json(const BoundaryAnalysis& r);
nlohmann::json design_json(const DesignQuery& q, const SensitivityRanges& r);
/// summary.json of `ccfm simulate`. `flags` (plausibility.hpp) go into `flags`
/// and, as their messages, after the `warnings`.
nlohmann::json summary_json(const Scenario& s, const SimulationResult& r, const RunMetrics& m,
                            const std::vector<std::string>& warnings, double wall_seconds,
                            const std::vector<PlausibilityFlag>& flags = {});
/// What summary.json says of the scenario alone: its provenance, as the text
/// it takes there, and the invariant final headways. It can be prepared while
/// the run steps (a 10^4-vehicle scenario's text takes milliseconds to escape).
struct SummaryPreamble {
  std::string provenance;
  std::vector<std::optional<double>> invariant_final_headways;
};
SummaryPreamble summary_preamble(const Scenario& s);
/// summary_json(...).dump(2) and a newline, the file's text, from the preamble
/// of the same scenario, without building an object per vehicle (10^4 of them
/// cost as much as the run's parse).
/// On a ring, `ring` adds "ring": the jam, its wave speed and amplitudes, and
/// each car's speeds and stops over the final window (ring_metrics.hpp).
std::string summary_text(const Scenario& s, const SummaryPreamble& pre, const SimulationResult& r, const RunMetrics& m,
                         const std::vector<std::string>& warnings, double wall_seconds,
                         const std::vector<PlausibilityFlag>& flags = {}, const RingMetrics* ring = nullptr);
nlohmann::json ring_metrics_json(const RingMetrics& m);
nlohmann::json bifurcation_point_json(const BifurcationPoint& p);
/// bifurcation.json of `ccfm bifurcation`: the boundary analysis the runs were
/// predicted from, the options, every point and the provenance.
nlohmann::json bifurcation_json(const Scenario& s, const BoundaryAnalysis& ba, const BifurcationOptions& opt,
                                const std::vector<BifurcationPoint>& points);
/// bifurcation.csv: one row per point, the columns in docs/commands/bifurcation.md.
std::string bifurcation_csv(const std::vector<BifurcationPoint>& points);

/// robust.json of `ccfm robust` (keys in docs/commands/robust.md); its provenance records r's samples and seed.
nlohmann::json robust_json(const Scenario& s, const RobustResult& r);
/// samples.csv: one row per Monte Carlo sample, the drawn values and the outcomes.
std::string robust_samples_csv(const RobustResult& r, bool simulated);

/// The columns of sweep.csv after the varied keys, in order (the simulation's
/// only with opt.simulate).
std::vector<std::string> sweep_columns(const SweepOptions& opt);
/// sweep.csv: one row per point in grid order, the varied keys first under
/// their own names, then sweep_columns (empty cells for absent values).
std::string sweep_csv(const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                      const std::vector<SweepResult>& results);
/// sweep.json: {"axes", "simulate", "points": [{key: value, ..., column: value}], "provenance"},
/// as text (two-space indented, one line per point): a study of 1e5 points is
/// written without building a tree of 1e5 objects.
std::string sweep_json(const Scenario& base, const std::vector<SweepAxis>& axes, const SweepOptions& opt,
                       const std::vector<SweepResult>& results);

}  // namespace ccfm
