#include "ccfm/studies/observed_pair.hpp"

#include <cmath>
#include <utility>

#include "ccfm/core/error.hpp"
#include "ccfm/sim/output.hpp"

namespace ccfm {

std::vector<ObservedPair> observed_pairs(const TrajectoryRecorder& rec) {
  const std::size_t n = rec.vehicles(), rows = rec.time.size();
  std::vector<ObservedPair> out;
  for (std::size_t i = 1; i < n; ++i) {
    ObservedPair p;
    p.label = "vehicle " + std::to_string(i);
    p.follower = static_cast<std::int64_t>(i);
    p.leader = p.follower - 1;
    p.time = rec.time;
    for (std::size_t k = 0; k < rows; ++k) {
      p.leader_position.push_back(rec.position[k * n + i - 1]);
      p.leader_speed.push_back(rec.speed[k * n + i - 1]);
      p.follower_position.push_back(rec.position[k * n + i]);
      p.follower_speed.push_back(rec.speed[k * n + i]);
    }
    out.push_back(std::move(p));
  }
  return out;
}

void validate_pair(const ObservedPair& p) {
  const std::size_t n = p.time.size();
  const std::pair<const char*, const std::vector<double>*> fields[] = {{"leader_position", &p.leader_position},
                                                                       {"leader_speed", &p.leader_speed},
                                                                       {"follower_position", &p.follower_position},
                                                                       {"follower_speed", &p.follower_speed}};
  for (const auto& [name, v] : fields)
    if (v->size() != n)
      throw InputError(p.label + ": " + name + " has " + std::to_string(v->size()) + " samples, time has " +
                       std::to_string(n));
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(p.time[k]))
      throw InputError(p.label + ": time[" + std::to_string(k) + "] = " + format_number(p.time[k]) + ": not finite");
    if (k > 0 && !(p.time[k] > p.time[k - 1]))
      throw InputError(p.label + ": time[" + std::to_string(k) + "] = " + format_number(p.time[k]) +
                       " is not after time[" + std::to_string(k - 1) + "] = " + format_number(p.time[k - 1]));
    for (const auto& [name, v] : fields)
      if (!std::isfinite((*v)[k]))
        throw InputError(p.label + ": " + name + "[" + std::to_string(k) + "] = " + format_number((*v)[k]) +
                         ": not finite");
  }
}

}  // namespace ccfm
