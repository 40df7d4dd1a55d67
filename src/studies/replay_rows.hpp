#pragma once
// Private to the library: what every replay of a follower behind its observed
// leader shares, whatever the law: the leader's path (its speed pinned to its
// positions), the follower's observed past before the replay starts, the
// replay's own rows on its grid and their cubic Hermite interpolant (for the
// delayed lookups and for the output at the record's sample times).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "ccfm/core/error.hpp"
#include "ccfm/core/hermite.hpp"
#include "ccfm/studies/replay.hpp"
#include "studies/observed_path.hpp"

namespace ccfm::detail {

inline constexpr double kPinningHalfWindow = 1.0;  // s: the leader speed's drift is averaged over 2 s

/// Throws InputError unless tau >= the step and the record covers [start - tau, start).
inline void check_replay_window(const std::vector<double>& t, double tau, const ReplaySettings& s) {
  if (!(tau >= s.step))
    throw InputError("replay: tau = " + format_number(tau) + " s is shorter than the step " + format_number(s.step) +
                     " s");
  if (!(s.start - tau >= t.front()) || !(s.start < t.back()))
    throw InputError("replay: start " + format_number(s.start) +
                     " s needs the record from start - tau = " + format_number(s.start - tau) + " s; it covers " +
                     format_number(t.front()) + " to " + format_number(t.back()) + " s");
}

/// The observed leader's path, its speed pinned to its positions (owned here:
/// the path refers to it, so this is neither copied nor moved).
class ObservedLeader {
 public:
  explicit ObservedLeader(const ObservedPair& pair)
      : speed_(pinned_speed(pair.time, pair.leader_position, pair.leader_speed, kPinningHalfWindow)),
        path_(pair.time, pair.leader_position, speed_) {}
  ObservedLeader(const ObservedLeader&) = delete;
  ObservedLeader& operator=(const ObservedLeader&) = delete;
  /// (position, speed) at q, as ObservedPath::at.
  std::pair<double, double> at(double q, std::size_t& hint) const { return path_.at(q, hint); }

 private:
  std::vector<double> speed_;
  ObservedPath path_;
};

/// The follower's rows X, U, A at start + j h, and its observed past before start.
class ReplayRows {
 public:
  ReplayRows(const ObservedPair& pair, const ReplaySettings& s)
      : past_(pair.time, pair.follower_position, pair.follower_speed),
        start_(s.start),
        h_(s.step),
        steps_(static_cast<std::size_t>(std::ceil((pair.time.back() - s.start) / s.step * (1 - 1e-12)))),
        X(steps_ + 1),
        U(steps_ + 1),
        A(steps_ + 1) {}

  std::size_t steps() const { return steps_; }
  const ObservedPath& past() const { return past_; }

  /// The observed (position, speed) at the replay's start, before the offsets.
  std::pair<double, double> start_state() {
    const auto v = past_.at(start_, hint_);
    hint_ = 0;
    return v;
  }

  /// (position, speed) at q: the observed past before the start, after it the
  /// Hermite interpolant of the rows up to `newest`.
  std::pair<double, double> at(double q, std::size_t newest) {
    if (q < start_) return past_.at(q, hint_);
    const double pos = (q - start_) / h_;
    auto j = static_cast<std::size_t>(pos);
    if (j >= newest) j = newest == 0 ? 0 : newest - 1;
    const double theta = pos - static_cast<double>(j);
    if (theta == 0.0 || j + 1 > newest) return {X[j], U[j]};
    const HermiteWeights w = hermite_weights(theta, h_);
    return {w(X[j], U[j], X[j + 1], U[j + 1]), w(U[j], A[j], U[j + 1], A[j + 1])};
  }

  /// The record's samples inside rows [0, done], by the same interpolant, into r.
  void sample(const std::vector<double>& t, std::size_t done, Replay& r) const {
    r.first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), start_) - t.begin());
    const double t_done = start_ + static_cast<double>(done) * h_;
    for (std::size_t k = r.first; k < t.size() && t[k] <= t_done * (1 + 1e-15) + 1e-12; ++k) {
      const double pos = (t[k] - start_) / h_;
      std::size_t j = std::min(static_cast<std::size_t>(pos), done == 0 ? 0 : done - 1);
      const double theta = std::min(pos - static_cast<double>(j), 1.0);
      if (done == 0) {
        r.position.push_back(X[0]);
        r.speed.push_back(U[0]);
        continue;
      }
      const HermiteWeights w = hermite_weights(theta, h_);
      r.position.push_back(w(X[j], U[j], X[j + 1], U[j + 1]));
      r.speed.push_back(w(U[j], A[j], U[j + 1], A[j + 1]));
    }
    if (!r.ok) r.failure += " (replay stopped there; " + std::to_string(r.position.size()) + " samples kept)";
  }

 private:
  ObservedPath past_;
  double start_, h_;
  std::size_t steps_;
  std::size_t hint_ = 0;

 public:
  std::vector<double> X, U, A;  // m, m/s, m/s^2 at start + j h
};

}  // namespace ccfm::detail
