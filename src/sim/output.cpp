#include "ccfm/sim/output.hpp"

#include <algorithm>
#include <charconv>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <string_view>
#include <system_error>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <pthread.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>

#include "ccfm/core/error.hpp"
#include "core/charconv.hpp"

namespace ccfm {

namespace fs = std::filesystem;

namespace {
// Six letters from the kernel's random source: a temporary's name cannot be
// guessed, so nobody can plant a link under it before the run creates it.
std::string random_suffix() {
  static constexpr char kLetters[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  unsigned char raw[6] = {};
  if (::getentropy(raw, sizeof raw) != 0) {
    const auto seed = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
    for (std::size_t k = 0; k < sizeof raw; ++k) raw[k] = static_cast<unsigned char>(seed >> (8 * k));
  }
  std::string s;
  for (unsigned char c : raw) s.push_back(kLetters[c % (sizeof kLetters - 1)]);
  return s;
}

// ".NAME.tmp.PID." followed by the random letters: the PID lets a later run
// tell a dead process's leftovers from a live one's (remove_dead_temporaries).
std::string temporary_prefix(const fs::path& target) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict, bug 105329) on "." + std::string.
  std::string name(1, '.');
  name.append(target.filename().string()).append(".tmp.").append(std::to_string(::getpid())).append(".");
  return name;
}
}  // namespace

AtomicFile::AtomicFile(fs::path target, bool external) : target_(std::move(target)), external_(external) {
  // Created exclusively and never through a link (O_EXCL | O_NOFOLLOW), with a
  // name nobody can predict: a planted symlink makes the open fail and another
  // name is tried, instead of the run writing through it to a file elsewhere.
  const std::string prefix = temporary_prefix(target_);
  int fd = -1, err = 0;
  for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
    tmp_ = target_.parent_path() / (prefix + random_suffix());
    fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    err = errno;
    if (fd < 0 && err != EEXIST) break;
  }
  // Messages name the file the user asked for, never the temporary one.
  if (fd < 0) throw InputError(target_.string() + ": cannot create (" + std::strerror(err) + ")");
  if (external_) {
    // Only the name is reserved: the library writing the file (NetCDF) opens it itself.
    ::close(fd);
    return;
  }
  f_ = ::fdopen(fd, "wb");
  if (!f_) {
    err = errno;
    ::close(fd);
    std::error_code ec;
    fs::remove(tmp_, ec);
    throw InputError(target_.string() + ": cannot create (" + std::strerror(err) + ")");
  }
}

std::size_t remove_dead_temporaries(const fs::path& dir) {
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    // ".NAME.tmp.PID" (before random names) or ".NAME.tmp.PID.LETTERS".
    const std::size_t at = name.rfind(".tmp.");
    if (name.size() < 2 || name[0] != '.' || at == std::string::npos || at == 0) continue;
    const std::string rest = name.substr(at + 5);
    const std::size_t dot = rest.find('.');
    const std::string pid_text = rest.substr(0, dot);
    if (pid_text.empty() || pid_text.size() > 9 || pid_text.find_first_not_of("0123456789") != std::string::npos)
      continue;
    if (dot != std::string::npos && rest.size() - dot - 1 != 6) continue;
    const auto pid = static_cast<pid_t>(std::stol(pid_text));
    // Only a process that no longer exists (ESRCH): a live one, or one we may
    // not signal (EPERM), may still be writing its file.
    if (pid <= 0 || pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    if (!it->is_symlink(rm) && !it->is_regular_file(rm)) continue;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

AtomicFile::~AtomicFile() {
  if (f_) std::fclose(f_);
  if (!committed_) {
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicFile::write(const std::string& s) {
  if (!f_) throw InputError(target_.string() + ": write after the file was finished");
  if (std::fwrite(s.data(), 1, s.size(), f_) != s.size())
    throw InputError(target_.string() + ": write failed (" + std::strerror(errno) + ")");
#ifdef __linux__
  // Every few MB, start writing what is written to the disk (without waiting):
  // finish()'s sync of a large file (26 MB: 14 ms) then waits for the rest only.
  unsynced_ += s.size();
  if (unsynced_ >= (4u << 20) && std::fflush(f_) == 0) {
    ::sync_file_range(fileno(f_), 0, 0, SYNC_FILE_RANGE_WRITE);  // a hint: finish() still syncs and checks
    unsynced_ = 0;
  }
#endif
}

void AtomicFile::finish() {
  if (finished_) return;
  finished_ = true;
  if (external_) {
    // The writer has closed it; make its bytes durable before the rename.
    const int fd = ::open(tmp_.c_str(), O_RDONLY | O_CLOEXEC);
    const bool ok = fd >= 0 && ::fsync(fd) == 0;
    const int err = errno;
    if (fd >= 0) ::close(fd);
    if (!ok) throw InputError(target_.string() + ": write failed (" + std::strerror(err) + ")");
    return;
  }
  if (!f_) return;
  const bool ok = std::fflush(f_) == 0 && ::fsync(fileno(f_)) == 0;
  const int err = errno;
  const int closed = std::fclose(f_);
  f_ = nullptr;
  if (!ok || closed != 0)
    throw InputError(target_.string() + ": write failed (" + std::strerror(ok ? errno : err) + ")");
}

void AtomicFile::commit() {
  if (committed_) return;
  finish();
  std::error_code ec;
  if (fs::is_directory(target_, ec))
    throw InputError(target_.string() + ": is a directory; cannot write the file there");
  fs::rename(tmp_, target_, ec);
  if (ec) throw InputError(target_.string() + ": cannot rename into place (" + ec.message() + ")");
  committed_ = true;
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

OutputSet::OutputSet(fs::path dir, std::string what) : dir_(std::move(dir)), what_(std::move(what)) {
  const std::string name = what_ + " " + dir_.string();
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!fs::is_directory(dir_))
    throw InputError(name + ": cannot create the directory" +
                     (ec ? " (" + ec.message() + ")" : " (a file is in the way)"));
  if (::access(dir_.c_str(), W_OK | X_OK) != 0)
    throw InputError(name + ": the directory is not writable (" + std::strerror(errno) + ")");
  lock_fd_ = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (lock_fd_ < 0) throw InputError(name + ": cannot open the directory (" + std::strerror(errno) + ")");
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (err == EWOULDBLOCK)
      throw InputError(name + ": another ccfm run is writing into this directory; wait for it or choose another one");
    throw InputError(name + ": cannot lock the directory (" + std::strerror(err) + ")");
  }
  // Under the lock no other ccfm run writes here: what a killed run left is removed.
  remove_dead_temporaries(dir_);
}

OutputSet::~OutputSet() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
}

namespace {
// SIGINT, SIGTERM and SIGHUP held off while a set's files are renamed into
// place: a signal between two renames would leave the new run's first file
// beside the old run's second. One that arrives meanwhile acts once the set is
// whole (a handler sets its flag; the default action ends the process).
class SignalsHeld {
 public:
  SignalsHeld() {
    sigset_t held;
    sigemptyset(&held);
    for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&held, s);
    ok_ = ::pthread_sigmask(SIG_BLOCK, &held, &old_) == 0;
  }
  ~SignalsHeld() {
    if (ok_) ::pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SignalsHeld(const SignalsHeld&) = delete;
  SignalsHeld& operator=(const SignalsHeld&) = delete;

 private:
  sigset_t old_{};
  bool ok_ = false;
};
}  // namespace

void OutputSet::commit() {
  for (AtomicFile* f : files_) f->finish();
  const SignalsHeld held;
  for (AtomicFile* f : files_) {
    std::error_code ec;
    if (fs::is_directory(f->target(), ec))
      throw InputError(f->target().string() + ": is a directory; cannot write the file there (nothing was changed)");
  }
  // Keep each previous file under a backup name until every rename has succeeded.
  struct Done {
    fs::path target, backup;
    bool had_old;
  };
  std::vector<Done> done;
  auto undo = [&] {
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      std::error_code ec;
      if (it->had_old)
        fs::rename(it->backup, it->target, ec);
      else
        fs::remove(it->target, ec);
    }
  };
  for (AtomicFile* f : files_) {
    std::string backup(1, '.');  // appended, not concatenated: see the GCC 12 note above
    backup.append(f->target().filename().string()).append(".old.").append(std::to_string(::getpid()));
    Done d{f->target(), f->target().parent_path() / backup, false};
    std::error_code ec;
    if (fs::is_regular_file(d.target, ec)) {
      fs::rename(d.target, d.backup, ec);
      if (ec) {
        undo();
        throw InputError(d.target.string() + ": cannot replace the previous file (" + ec.message() +
                         "; nothing was changed)");
      }
      d.had_old = true;
    }
    fs::rename(f->temporary(), d.target, ec);
    if (ec) {
      if (d.had_old) fs::rename(d.backup, d.target, ec);
      undo();
      throw InputError(d.target.string() + ": cannot rename into place (" + ec.message() + "; nothing was changed)");
    }
    f->mark_committed();
    done.push_back(d);
  }
  // Removing a large previous file is the kernel freeing its blocks (6 ms for a
  // 26 MB trajectory): each but the last on a thread of its own.
  std::vector<std::thread> removing;
  for (std::size_t j = 0; j < done.size(); ++j) {
    if (!done[j].had_old) continue;
    auto remove = [path = done[j].backup] {
      std::error_code ec;
      fs::remove(path, ec);
    };
    if (j + 1 == done.size()) {
      remove();
      continue;
    }
    try {
      removing.emplace_back(remove);
    } catch (const std::system_error&) {  // no thread to be had: the files are in place, so here
      remove();
    }
  }
  for (std::thread& t : removing) t.join();
  for (const fs::path& p : stale_) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) fs::remove(p, ec);
  }
}

// The write-behind thread: committed blocks' picked rows, emitted in order.
struct SampledObserver::Behind {
  struct Batch {
    std::vector<double> t, ends;
    std::size_t picked, vehicles;
    const LeaderProfile* leader;
    std::function<void()> task;  // then_behind's, in place of rows
  };
  std::mutex m;
  std::condition_variable wake, done;
  std::deque<Batch> queue;
  std::vector<std::vector<double>> spare;  // emitted rows' storage, for the next commits
  std::vector<double> rows;                // one picked step's rows, platoon-major (emit_picked)
  bool stop = false, busy = false;
  std::exception_ptr error;
  std::thread worker;
};

SampledObserver::SampledObserver(double sample_every) : clock_(sample_every), plan_(sample_every) {}

SampledObserver::~SampledObserver() { stop_behind(); }

void SampledObserver::emit_behind() {
  if (behind_) return;
  behind_ = std::make_unique<Behind>();
  Behind& b = *behind_;
  b.worker = std::thread([this, &b] {
    std::unique_lock lock(b.m);
    for (;;) {
      b.wake.wait(lock, [&] { return b.stop || !b.queue.empty(); });
      if (b.stop) return;
      Behind::Batch batch = std::move(b.queue.front());
      b.queue.pop_front();
      b.busy = true;
      lock.unlock();
      if (!b.error) try {
          if (batch.task) batch.task();
          emit_picked(batch.t, batch.ends, batch.picked, batch.vehicles, batch.leader, b.rows);
        } catch (...) {
          b.error = std::current_exception();
        }
      lock.lock();
      b.busy = false;
      b.spare.push_back(std::move(batch.ends));
      b.done.notify_all();
    }
  });
}

void SampledObserver::wait_behind() {
  if (!behind_) return;
  Behind& b = *behind_;
  std::unique_lock lock(b.m);
  b.done.wait(lock, [&] { return b.queue.empty() && !b.busy; });
  if (b.error) std::rethrow_exception(b.error);
}

void SampledObserver::stop_behind() {
  if (!behind_) return;
  {
    std::lock_guard lock(behind_->m);
    behind_->stop = true;
  }
  behind_->wake.notify_all();
  behind_->worker.join();
  behind_.reset();
}

void SampledObserver::then_behind(std::function<void()> task) {
  if (!behind_) return task();
  Behind& b = *behind_;
  {
    std::lock_guard lock(b.m);
    b.queue.push_back({{}, {}, 0, 0, nullptr, std::move(task)});
  }
  b.wake.notify_one();
}

void SampledObserver::begin_block(const BlockInfo& b) {
  Open& o = open_[b.block % 2];
  o.vehicles = b.vehicles;
  o.held_acceleration = b.held_acceleration;
  o.leader = b.leader;
  o.k.clear();
  o.t.clear();
  for (std::size_t k = 1; k <= b.steps; ++k)
    if (plan_.take(b.t[k])) {
      o.k.push_back(k);
      o.t.push_back(b.t[k - 1]);
      o.t.push_back(b.t[k]);
    }
  o.ends.resize(o.k.size() * 6 * b.vehicles);
}

// Kept vehicle by vehicle, six values a picked step side by side: the engine's
// thread writes each vehicle's picks in one short run. Platoon-major (x0 of
// every vehicle, then u0, ...), each pick's store went to its own cache line,
// and at 10^4 vehicles those stores were 4% of the run, on the thread that
// sets its pace; the transposition is emit_picked's, mostly on the writer's.
void SampledObserver::vehicle_block(const VehicleBlock& v) {
  Open& o = open_[v.block % 2];
  const std::size_t picked = o.k.size();
  if (picked == 0) return;
  double* e = &o.ends[v.vehicle * picked * 6];
  for (std::size_t p = 0; p < picked; ++p, e += 6) {
    const std::size_t k = o.k[p];
    e[0] = v.x[k - 1];
    e[1] = v.u[k - 1];
    e[2] = v.a[k - 1];
    e[3] = v.x[k];
    e[4] = v.u[k];
    e[5] = o.held_acceleration ? v.a[k - 1] : v.a[k];
  }
}

void SampledObserver::emit_picked(const std::vector<double>& t, const std::vector<double>& ends, std::size_t picked,
                                  std::size_t n1, const LeaderProfile* leader, std::vector<double>& rows) {
  rows.resize(6 * n1);
  double* r = rows.data();
  for (std::size_t p = 0; p < picked; ++p) {
    const double* e = &ends[p * 6];
    for (std::size_t i = 0; i < n1; ++i, e += picked * 6)
      for (std::size_t j = 0; j < 6; ++j) r[j * n1 + i] = e[j];
    step(StepData{t[2 * p], t[2 * p + 1], r, r + n1, r + 2 * n1, r + 3 * n1, r + 4 * n1, r + 5 * n1, n1, leader});
  }
}

void SampledObserver::commit_block() {
  Open& o = open_[committed_.load() % 2];
  const std::size_t n1 = o.vehicles;
  if (behind_ && !o.k.empty()) {
    // The block's rows go to the thread; the open block takes storage it is done with.
    Behind& b = *behind_;
    std::unique_lock lock(b.m);
    b.done.wait(lock, [&] { return b.queue.size() < 2; });
    std::vector<double> ends;
    if (!b.spare.empty()) ends = std::move(b.spare.back()), b.spare.pop_back();
    std::swap(ends, o.ends);
    b.queue.push_back({o.t, std::move(ends), o.k.size(), n1, o.leader, {}});
    lock.unlock();
    b.wake.notify_one();
    o.k.clear();
    committed_.fetch_add(1);
    return;
  }
  emit_picked(o.t, o.ends, o.k.size(), n1, o.leader, rows_);
  o.k.clear();
  committed_.fetch_add(1);
}

void SampledObserver::discard_block() {
  // Every open block is forgotten; the next one begins at the first uncommitted.
  for (Open& o : open_) o.k.clear();
  plan_ = clock_;
}

void TrajectoryRecorder::record(const StepData& s, double t) {
  vehicles_ = s.vehicles;
  time.push_back(t);
  for (std::size_t i = 0; i < s.vehicles; ++i) {
    const StepData::Point p = s.at(i, t);
    position.push_back(p.x);
    speed.push_back(p.u);
    acceleration.push_back(p.a);
  }
}

void TrajectoryRecorder::reserve(std::size_t rows, std::size_t vehicles) {
  time.reserve(rows);
  for (std::vector<double>* v : {&position, &speed, &acceleration}) v->reserve(rows * vehicles);
}

void TrajectoryRecorder::start(const StepData& s) {
  clock_.start(s, [this](const StepData& st, double t) { record(st, t); });
  sync_plan();
}

void TrajectoryRecorder::step(const StepData& s) {
  clock_.step(s, [this](const StepData& st, double t) { record(st, t); });
}

TrajectoryCsvWriter::TrajectoryCsvWriter(const fs::path& path, double sample_every, bool behind)
    : TrajectoryWriter(sample_every), file_(path) {
  file_.write("time_s,vehicle,position_m,speed_mps,acceleration_mps2,headway_m,relative_speed_mps\n");
  if (behind) emit_behind();
}

TrajectoryCsvWriter::~TrajectoryCsvWriter() { stop_behind(); }

namespace {
// printf's %.<precision>g, followed by `sep`, at `out` with 40 chars of room
// (detail::general_chars: the same text as printf, correctly rounded; the
// CSV's cost was its numbers).
char* put(char* out, double v, int precision, char sep) {
  char* end = detail::general_chars(out, out + 39, v, precision);
  *end = sep;
  return end + 1;
}
}  // namespace

void TrajectoryCsvWriter::write_sample(const StepData& s, double t) {
  // A row is built in place and appended once (appending each cell cost as
  // much as formatting it): the time, the index, five numbers, 40 chars each.
  char row[6 * 40 + 24];
  StepData::Point lead = s.at(0, t);
  char time[40];
  const auto tn = static_cast<std::size_t>(detail::general_chars(time, time + sizeof time, t, 10) - time);
  char* p = row;
  p = std::copy_n(time, tn, p);
  p = std::copy_n(",0,", 3, p);
  p = put(p, lead.x, 12, ',');
  p = put(p, lead.u, 12, ',');
  p = put(p, lead.a, 10, ',');
  p = std::copy_n(",\n", 2, p);
  buf_.append(row, p);
  for (std::size_t i = 1; i < s.vehicles; ++i) {
    const StepData::Point v = s.at(i, t);
    p = std::copy_n(time, tn, row);
    *p++ = ',';
    p = std::to_chars(p, p + 24, i).ptr;
    *p++ = ',';
    p = put(p, v.x, 12, ',');
    p = put(p, v.u, 12, ',');
    p = put(p, v.a, 10, ',');
    p = put(p, lead.x - v.x, 12, ',');
    p = put(p, lead.u - v.u, 10, '\n');
    buf_.append(row, p);
    lead = v;
  }
  if (buf_.size() > (1u << 20)) {
    file_.write(buf_);
    buf_.clear();
  }
}

void TrajectoryCsvWriter::start_flush() {
  // The sync of a few MB takes milliseconds the caller can spend on its summary.
  then_behind([this] {
    file_.write(buf_);
    buf_.clear();
    file_.finish();
  });
}

void TrajectoryCsvWriter::flush() {
  wait_behind();
  if (buf_.empty()) return;  // start_flush() wrote it
  file_.write(buf_);
  buf_.clear();
}

void TrajectoryCsvWriter::start(const StepData& s) {
  clock_.start(s, [this](const StepData& st, double t) { write_sample(st, t); });
  sync_plan();
}

void TrajectoryCsvWriter::step(const StepData& s) {
  // Sample times k * every in (t0, t1], interpolated on the step's dense output.
  clock_.step(s, [this](const StepData& st, double t) { write_sample(st, t); });
  if (!buf_.empty() && buf_.size() > (1u << 16)) {
    file_.write(buf_);
    buf_.clear();
  }
}

}  // namespace ccfm
