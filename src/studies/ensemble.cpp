#include "ccfm/studies/ensemble.hpp"

#include "ccfm/core/error.hpp"
#include "ccfm/core/parallel.hpp"
#include "ccfm/sim/output.hpp"
#include "ccfm/sim/resources.hpp"

namespace ccfm {

namespace {
EnsembleRun run_member(const SimulationCase& s, const EnsembleOptions& o) {
  EnsembleRun out;
  try {
    validate_simulation(s);
  } catch (const InputError& e) {
    out.error = e.what();
    return out;
  }
  MetricsObserver metrics(s.platoon.size(), s.simulation.epsilon, s.simulation.duration, s.simulation.window);
  if (o.sample_every > 0) {
    TrajectoryRecorder rec(o.sample_every);
    rec.reserve(recorded_rows(s.simulation.duration, o.sample_every), s.platoon.size() + 1);
    ObserverList both({&metrics, &rec});
    out.result = simulate(s, both, o.cancel);
    out.time = std::move(rec.time);
    out.position = std::move(rec.position);
    out.speed = std::move(rec.speed);
    out.acceleration = std::move(rec.acceleration);
  } else {
    out.result = simulate(s, metrics, o.cancel);
  }
  out.metrics = metrics.result();
  return out;
}
}  // namespace

StudyEstimate estimate_ensemble(const std::vector<SimulationCase>& members, const EnsembleOptions& o) {
  StudyEstimate e(study_workers(o.threads));
  for (const SimulationCase& s : members) {
    SimulationCase sampled = s;
    if (o.sample_every > 0) sampled.simulation.sample_every = o.sample_every;
    try {
      validate_simulation(s);
    } catch (const InputError&) {
      continue;  // not run: its error is its result
    }
    e.add_simulations(estimate_resources(sampled), 1, o.sample_every > 0);
    e.kept_bytes += 400.0 + 64.0 * static_cast<double>(s.platoon.size());  // the member's metrics
  }
  return e;
}

std::vector<EnsembleRun> simulate_ensemble(const std::vector<SimulationCase>& members, const EnsembleOptions& o) {
  if (o.sample_every < 0)
    throw ValidationError("sample_every", format_number(o.sample_every), "must be >= 0 s (0: no trajectory)");
  std::vector<EnsembleRun> runs(members.size());
  parallel_for(members.size(), o.threads, [&](std::size_t j) { runs[j] = run_member(members[j], o); });
  return runs;
}

}  // namespace ccfm
