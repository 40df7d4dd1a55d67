// Two wavefront engines on one platoon, on two threads (run_pipelined).
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "sim/drive.hpp"
#include "sim/wavefront/engine.hpp"

namespace ccfm::detail {
namespace wavefront {
namespace {

// The front half runs block b + 1 while the rear half finishes block b, the
// rear reading the front's last vehicle from a handoff column (two, by the
// block's parity). The observers see at most two open blocks; the rear
// commits each. A unit of drive() is one front block; once the front is done
// (or stopped) the rear finishes what the front has run. A breakdown in either
// half stops both: the open blocks are discarded, and the run goes on from the
// first uncommitted block on one engine, which finds and shows the stop
// exactly as alone (the steps are deterministic). An interruption lets the
// rear catch up first, so that the run ends on a whole block, every vehicle's
// final state at the same time.
class Pipeline {
 public:
  Pipeline(const SimContext& c, BlockObserver& obs)
      : c_(c),
        obs_(obs),
        n1_(c.n + 1),
        front_(c, obs, 0, n1_ / 2, true, kPipelineBlockSteps),
        rear_(c, obs, n1_ / 2, n1_, false, kPipelineBlockSteps) {}
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;
  // An exception (an observer's) must not leave the rear running.
  ~Pipeline() {
    if (!rear_thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    rear_thread_.join();
  }

  void start() {
    std::vector<double> x(n1_), u(n1_), a(n1_);
    front_.initial_state(x, u, a);
    rear_.initial_state(x, u, a);
    show_start(obs_, c_, x, u, a);
    rear_thread_ = std::thread([this] { rear_loop(); });
  }
  bool more() const { return one_ ? one_->more() : !joined_; }
  bool advance(SimulationResult& res) {
    if (one_) return one_->advance(res);
    if (front_.more(t_) && front_block()) return true;
    join();
    if (broke_) go_on_alone(res);
    return true;
  }
  void interrupt(SimulationResult& res) {
    if (one_) return;  // between its blocks none is open
    join();
    if (broke_)
      go_on_alone(res);  // which sets the final time, the committed blocks'
    else
      res.final_time = t_committed_;
  }
  void finish(SimulationResult& res) {
    if (one_) {
      one_->finish(res);
      return;
    }
    res.steps = steps_;
    res.final_time = t_committed_;
    res.final_position.assign(n1_, 0.0);
    res.final_speed.assign(n1_, 0.0);
    front_.state_at_end(res.final_position, res.final_speed);
    rear_.state_at_end(res.final_position, res.final_speed);
    res.history_rows = front_.history_rows();
  }

 private:
  // Block b_ of the front half; false when the pipeline stopped (a breakdown in either half).
  bool front_block() {
    const std::size_t b = b_;
    {
      // Block b starts once b - 2 is committed: the handoff slot is free, two blocks at most are open.
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return committed_ + 1 >= b || stop_; });
      if (stop_) return false;
    }
    const std::size_t K = front_.next_block(t_, b);
    front_.set_handoff(nullptr, &hand_[b % 2]);
    const std::size_t bad = front_.advance_block(K, b, true);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (bad <= K) {
        stop_ = broke_ = true;
      } else {
        t_ = front_.block_end();
        front_.end_block();
        front_done_ = ++b_;
      }
    }
    cv_.notify_all();
    return bad > K;
  }

  void rear_loop() {
    try {
      double t = 0.0;
      for (std::size_t b = 0;; ++b) {
        {
          std::unique_lock<std::mutex> lock(mutex_);
          cv_.wait(lock, [&] { return front_done_ > b || stop_ || front_finished_; });
          if (front_done_ <= b || stop_) return;
        }
        const std::size_t K = rear_.next_block(t, b);
        rear_.set_handoff(&hand_[b % 2], nullptr);
        const std::size_t bad = rear_.advance_block(K, b, false);
        std::lock_guard<std::mutex> lock(mutex_);
        if (bad <= K) {
          stop_ = broke_ = true;
          cv_.notify_all();
          return;
        }
        obs_.commit_block();
        t = rear_.block_end();
        rear_.end_block();
        committed_ = b + 1;
        steps_ += K;
        t_committed_ = t;
        cv_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      failure_ = std::current_exception();
      stop_ = true;
      cv_.notify_all();
    }
  }

  // The rear commits every block the front has run (or stops at a breakdown).
  void join() {
    if (joined_) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      front_finished_ = true;
    }
    cv_.notify_all();
    rear_thread_.join();
    joined_ = true;
    if (failure_) std::rethrow_exception(failure_);
  }

  // After a breakdown: the committed blocks again, silently, on one engine, which goes on from there.
  void go_on_alone(SimulationResult& res) {
    obs_.discard_block();
    one_.emplace(c_, obs_, 0, 0, true, kPipelineBlockSteps);  // the pipeline's blocks: `committed_` counts them
    res.steps = 0;
    one_->skip(committed_, res);
  }

  const SimContext& c_;
  BlockObserver& obs_;
  std::size_t n1_;
  WavefrontEngine front_, rear_;
  std::optional<WavefrontEngine> one_;  // after a breakdown
  std::thread rear_thread_;
  bool joined_ = false;
  double t_ = 0.0;     // the front's time
  std::size_t b_ = 0;  // the front's next block
  Column hand_[2];
  // Shared with the rear, under mutex_.
  std::mutex mutex_;
  std::condition_variable cv_;
  std::size_t front_done_ = 0, committed_ = 0, steps_ = 0;
  bool stop_ = false, front_finished_ = false, broke_ = false;
  double t_committed_ = 0.0;
  std::exception_ptr failure_;
};

}  // namespace
}  // namespace wavefront

SimulationResult run_pipelined(const SimContext& c, BlockObserver& obs) {
  wavefront::Pipeline p(c, obs);
  return drive(c, p, obs);
}

}  // namespace ccfm::detail
