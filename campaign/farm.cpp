#include "campaign/farm.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio.hpp>
#include <boost/process.hpp>
#include <boost/process/extend.hpp>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#include <fcntl.h>
#include <sys/file.h>

#include "campaign/campaign.hpp"
#include "io/config_reader.hpp"
#include "io/errors.hpp"

namespace breakup::campaign {

namespace fs = std::filesystem;
namespace bp = boost::process;
namespace asio = boost::asio;

namespace {

/// Completed wall times kept for the median-based timeout (bounded: the driver's memory does not grow with
/// N).
constexpr std::size_t kWallTimeWindow = 101;
/// Completed runs needed before the median-based timeout applies.
constexpr std::size_t kTimeoutMinSamples = 5;

std::string last_line_of(const fs::path& path) {
  std::ifstream stream(path);
  std::string line, last;
  while (std::getline(stream, line))
    if (!line.empty()) last = line;
  return last;
}

std::string format_duration(double seconds) {
  if (seconds < 0.0) return "?";
  const auto total = static_cast<long long>(std::llround(seconds));
  std::ostringstream text;
  if (total >= 3600) text << total / 3600 << "h";
  if (total >= 60) text << (total % 3600) / 60 << "m";
  text << total % 60 << "s";
  return text.str();
}

}  // namespace

// ---- RunSet
// --------------------------------------------------------------------------------------------------

RunSet::RunSet(const io::CampaignManifest& manifest)
    : first_(manifest.first_run), end_(manifest.end_run), only_(manifest.only_runs) {
  std::sort(only_.begin(), only_.end());
  only_.erase(std::unique(only_.begin(), only_.end()), only_.end());
}

std::uint64_t RunSet::size() const {
  return only_.empty() ? end_ - first_ : only_.size();
}

std::optional<std::uint64_t> RunSet::first_at_or_after(std::uint64_t id) const {
  if (!only_.empty()) {
    const auto found = std::lower_bound(only_.begin(), only_.end(), id);
    if (found == only_.end()) return std::nullopt;
    return *found;
  }
  const std::uint64_t candidate = std::max(id, first_);
  if (candidate >= end_) return std::nullopt;
  return candidate;
}

// ---- Dispatcher
// ----------------------------------------------------------------------------------------------

Dispatcher::Dispatcher(io::CampaignPaths paths, const io::CampaignManifest& manifest, std::uint64_t seed,
                       FarmSettings settings)
    : paths_(std::move(paths)),
      set_(manifest),
      seed_(seed),
      settings_(std::move(settings)),
      journal_(paths_.journal()),
      failures_(io::read_failures(paths_.journal())) {}

fs::path attempt_log_file(const io::CampaignPaths& paths, const Attempt& attempt) {
  return paths.logs() /
         ("run_" + std::to_string(attempt.run_id) + ".attempt_" + std::to_string(attempt.attempt) + ".log");
}

fs::path Dispatcher::log_file(const Attempt& attempt) const {
  return attempt_log_file(paths_, attempt);
}

int Dispatcher::attempt_limit(std::uint64_t run_id) const {
  const auto extended = extended_limits_.find(run_id);
  return extended == extended_limits_.end() ? settings_.max_attempts : extended->second;
}

std::uint64_t Dispatcher::scan() {
  std::uint64_t to_do = 0;
  for (std::optional<std::uint64_t> k = set_.first_at_or_after(0); k; k = set_.first_at_or_after(*k + 1)) {
    const fs::path file = paths_.run_file(*k);
    if (fs::exists(file)) {
      std::string problem;
      const std::optional<io::RunFileSummary> summary = io::validate_run_file(file, seed_, *k, &problem);
      if (summary) {
        ++ended_;
        if (summary->outcome == io::RunOutcome::completed) {
          ++completed_;
        } else {
          ++failed_;
        }
        continue;
      }
      journal_.note("invalid run file removed: " + problem);
      std::fprintf(stderr, "invalid run file removed (the run goes again): %s\n", problem.c_str());
      fs::remove(file);
    }
    const auto failure = failures_.find(*k);
    if (failure != failures_.end() && failure->second.attempts >= settings_.max_attempts) {
      if (!settings_.retry_exhausted) {
        ++ended_;
        ++failed_;
        continue;
      }
      extended_limits_[*k] = failure->second.attempts + settings_.max_attempts;
    }
    ++to_do;
  }
  cursor_ = set_.first_at_or_after(0);
  return to_do;
}

bool Dispatcher::has_work() const {
  if (!retries_.empty()) return true;
  for (std::optional<std::uint64_t> k = cursor_; k; k = set_.first_at_or_after(*k + 1)) {
    const auto failure = failures_.find(*k);
    const int failed = failure == failures_.end() ? 0 : failure->second.attempts;
    if (!fs::exists(paths_.run_file(*k)) && failed < attempt_limit(*k)) return true;
  }
  return false;
}

std::optional<Attempt> Dispatcher::next() {
  if (stopping()) return std::nullopt;
  if (!retries_.empty()) {
    const std::uint64_t k = *retries_.begin();
    retries_.erase(retries_.begin());
    return Attempt{k, failures_[k].attempts + 1};
  }
  while (cursor_) {
    const std::uint64_t k = *cursor_;
    cursor_ = set_.first_at_or_after(k + 1);
    const auto failure = failures_.find(k);
    const int failed = failure == failures_.end() ? 0 : failure->second.attempts;
    if (fs::exists(paths_.run_file(k)) || failed >= attempt_limit(k)) continue;
    return Attempt{k, failed + 1};
  }
  return std::nullopt;
}

void Dispatcher::started(const Attempt& attempt, long pid) {
  ++running_;
  journal_.start(attempt.run_id, attempt.attempt, pid);
}

void Dispatcher::record_final(bool failed) {
  ++ended_;
  ++ended_this_session_;
  if (failed) {
    ++failed_;
  } else {
    ++completed_;
  }
  if (!halted_ && ended_ >= settings_.halt_min_ended &&
      static_cast<double>(failed_) > settings_.halt_fail_fraction * static_cast<double>(ended_)) {
    halted_ = true;
    stop_reason_ = std::to_string(failed_) + " of " + std::to_string(ended_) +
                   " ended runs failed (more than " +
                   io::format_number(100.0 * settings_.halt_fail_fraction) + " %): dispatch halted";
    journal_.note(stop_reason_);
  }
}

void Dispatcher::ended(const Attempt& attempt, const AttemptEnd& end) {
  --running_;
  const fs::path log = log_file(attempt);
  if (end.kind == AttemptEnd::Kind::killed_by_stop) {
    journal_.note("run " + std::to_string(attempt.run_id) + " attempt " + std::to_string(attempt.attempt) +
                  " stopped with the campaign (not counted)");
    return;
  }
  io::RunOutcome outcome = io::RunOutcome::crashed;
  std::string message;
  std::optional<io::RunFileSummary> summary;
  if (end.kind == AttemptEnd::Kind::timed_out) {
    outcome = io::RunOutcome::timeout;
    message = "killed after the run timeout of " + io::format_number(timeout_s()) + " s";
  } else if (end.kind == AttemptEnd::Kind::signaled) {
    message = std::string("worker killed by signal ") + std::to_string(end.code) + " (" +
              ::strsignal(end.code) + ")";
  } else if (end.code == kWorkerCompleted || end.code == kWorkerSimulationFailed) {
    std::string problem;
    summary = io::validate_run_file(paths_.run_file(attempt.run_id), seed_, attempt.run_id, &problem,
                                    io::RunFileCheck::attributes);
    const bool expected =
        summary && ((summary->outcome == io::RunOutcome::completed) == (end.code == kWorkerCompleted));
    if (expected) {
      outcome = summary->outcome;
      message = summary->message;
    } else {
      outcome = io::RunOutcome::invalid_file;
      message = summary ? "run file status " + std::string(io::to_string(summary->outcome)) +
                              " contradicts the worker's exit code " + std::to_string(end.code)
                        : "invalid run file: " + problem;
      summary.reset();
      std::error_code ignored;
      fs::remove(paths_.run_file(attempt.run_id), ignored);
    }
  } else if (end.code == kWorkerOutOfMemory) {
    outcome = io::RunOutcome::out_of_memory;
    message = "worker ran out of its memory limit";
  } else if (end.code == kWorkerStorageFailed) {
    // Not the run's fault: no attempt counted, nothing more dispatched; the run goes again on resume.
    storage_failed_ = true;
    if (stop_reason_.empty()) {
      std::string last = last_line_of(log);
      if (last.rfind("error: ", 0) == 0) last.erase(0, 7);
      stop_reason_ = "run " + std::to_string(attempt.run_id) + ": the storage refused a write (" + last + ")";
    }
    remove_run_temporaries(attempt.run_id);
    try {
      journal_.note("stopped: " + stop_reason_ + " (attempt not counted)");
    } catch (const std::exception&) {
      // the journal is on the same full disk: the message goes to the terminal only
    }
    return;
  } else if (end.code == kWorkerBadInput) {
    aborted_ = true;
    stop_reason_ = "run " + std::to_string(attempt.run_id) + ": bad input: " + last_line_of(log);
    journal_.note("campaign aborted: " + stop_reason_);
    return;
  } else {
    message = "worker exited with code " + std::to_string(end.code) + ": " + last_line_of(log);
  }
  journal_.end(attempt.run_id, attempt.attempt, outcome, summary ? summary->wall_s : end.wall_s, message);
  if (summary) {
    const bool completed = outcome == io::RunOutcome::completed;
    if (completed) {
      recent_wall_s_.push_back(end.wall_s);
      if (recent_wall_s_.size() > kWallTimeWindow) recent_wall_s_.pop_front();
      std::error_code ignored;
      fs::remove(log, ignored);
    }
    record_final(!completed);
    return;
  }
  // A worker killed while writing leaves its hidden temporary: it never counts, and it goes now.
  remove_run_temporaries(attempt.run_id);
  io::FailureHistory& history = failures_[attempt.run_id];
  ++history.attempts;
  history.last = outcome;
  history.message = message;
  history.wall_s = end.wall_s;
  if (history.attempts < attempt_limit(attempt.run_id)) {
    retries_.insert(attempt.run_id);
  } else {
    record_final(true);
  }
}

void Dispatcher::remove_run_temporaries(std::uint64_t run_id) const {
  const std::string temporary_prefix = "." + paths_.run_file(run_id).filename().string() + ".tmp";
  std::error_code ignored;
  for (const auto& entry : fs::directory_iterator(paths_.runs(), ignored))
    if (entry.path().filename().string().rfind(temporary_prefix, 0) == 0) fs::remove(entry.path(), ignored);
}

void Dispatcher::request_stop(const std::string& reason) {
  if (stop_requested_) return;
  stop_requested_ = true;
  stop_reason_ = reason;
  journal_.note("stop requested: " + reason);
}

double Dispatcher::timeout_s() const {
  if (recent_wall_s_.size() < kTimeoutMinSamples) return settings_.run_timeout_s;
  std::vector<double> sorted(recent_wall_s_.begin(), recent_wall_s_.end());
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  const double median = sorted[sorted.size() / 2];
  return std::min(settings_.run_timeout_s,
                  std::max(settings_.min_timeout_s, settings_.timeout_factor * median));
}

ProgressCounts Dispatcher::counts() const {
  ProgressCounts counts;
  counts.total = set_.size();
  counts.ended = ended_;
  counts.completed = completed_;
  counts.failed = failed_;
  counts.running = running_;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - session_start_).count();
  if (ended_this_session_ > 0 && elapsed > 0.0) {
    counts.runs_per_s = static_cast<double>(ended_this_session_) / elapsed;
    counts.eta_s = static_cast<double>(counts.total - std::min(counts.total, ended_)) / counts.runs_per_s;
  }
  return counts;
}

void Dispatcher::write_progress(const std::string& state) const {
  const ProgressCounts c = counts();
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  std::ostringstream text;
  text.precision(17);
  text << "{\n  \"state\": \"" << state << "\",\n  \"total\": " << c.total << ",\n  \"ended\": " << c.ended
       << ",\n  \"completed\": " << c.completed << ",\n  \"failed\": " << c.failed
       << ",\n  \"running\": " << c.running << ",\n  \"runs_per_s\": " << c.runs_per_s
       << ",\n  \"eta_s\": " << c.eta_s << ",\n  \"driver_pid\": " << ::getpid()
       << ",\n  \"driver_cpu_s\": " << cpu_s << ",\n  \"driver_max_rss_kb\": " << usage.ru_maxrss
       << ",\n  \"updated_unix_s\": " << std::time(nullptr) << "\n}\n";
  // Whole or not at all: a full disk keeps the last complete progress.json (it was left empty).
  try {
    io::write_text_atomically(paths_.progress(), text.str());
  } catch (const std::exception& error) {
    if (!progress_write_failed_)
      std::fprintf(stderr, "warning: %s not updated: %s\n", paths_.progress().c_str(), error.what());
    progress_write_failed_ = true;
  }
}

void Dispatcher::print_progress_line(bool final) const {
  if (::isatty(STDERR_FILENO) == 0) {
    // One whole line every progress_interval_s, for a log file (Slurm's, a redirect).
    if (!(settings_.progress_interval_s > 0.0)) return;
    const auto now = std::chrono::steady_clock::now();
    if (!final && std::chrono::duration<double>(now - last_line_).count() < settings_.progress_interval_s)
      return;
    last_line_ = now;
    const ProgressCounts c = counts();
    std::fprintf(stderr, "progress %llu/%llu done, %llu failed, %llu running, %.3g runs/s, ETA %s%s\n",
                 static_cast<unsigned long long>(c.ended), static_cast<unsigned long long>(c.total),
                 static_cast<unsigned long long>(c.failed), static_cast<unsigned long long>(c.running),
                 c.runs_per_s, format_duration(c.eta_s).c_str(), final ? " (session ended)" : "");
    std::fflush(stderr);
    return;
  }
  if (final) return;
  const ProgressCounts c = counts();
  std::fprintf(stderr, "\r\033[K%llu/%llu done, %llu failed, %llu running, %.2f runs/s, ETA %s",
               static_cast<unsigned long long>(c.ended), static_cast<unsigned long long>(c.total),
               static_cast<unsigned long long>(c.failed), static_cast<unsigned long long>(c.running),
               c.runs_per_s, format_duration(c.eta_s).c_str());
  std::fflush(stderr);
}

// ---- Local backend
// -------------------------------------------------------------------------------------------

namespace {

/// Runs in the forked child before exec: own process group, die with the driver, memory limit.
struct WorkerProcessSetup : bp::extend::handler {
  rlim_t memory_limit_bytes = 0;
  pid_t driver = 0;
  template <class Executor>
  void on_exec_setup(Executor&) const {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != driver) ::_exit(127);  // the driver died before the death signal was armed
    if (memory_limit_bytes > 0) {
      const rlimit limit{memory_limit_bytes, memory_limit_bytes};
      ::setrlimit(RLIMIT_AS, &limit);
    }
  }
};

class LocalBackend final : public Backend {
 public:
  void run(Dispatcher& dispatcher) override;

 private:
  struct Slot {
    Attempt attempt;
    pid_t pid = 0;
    std::chrono::steady_clock::time_point start;
    bool timed_out = false;
    bool stopped = false;
  };

  void fill(Dispatcher& dispatcher);
  void reap(Dispatcher& dispatcher);
  void supervise(Dispatcher& dispatcher);
  void kill_all(bool stopped);

  std::vector<std::optional<Slot>> slots_;
  std::uint64_t memory_limit_bytes_ = 0;
  std::optional<std::chrono::steady_clock::time_point> kill_deadline_;
  std::chrono::steady_clock::time_point last_progress_;
};

void LocalBackend::fill(Dispatcher& dispatcher) {
  for (auto& slot : slots_) {
    if (slot) continue;
    const std::optional<Attempt> attempt = dispatcher.next();
    if (!attempt) return;
    const auto pid =
        static_cast<pid_t>(spawn_worker(dispatcher.settings().executable, dispatcher.paths().root, *attempt,
                                        dispatcher.log_file(*attempt), memory_limit_bytes_));
    slot = Slot{*attempt, pid, std::chrono::steady_clock::now(), false, false};
    dispatcher.started(*attempt, pid);
  }
}

void LocalBackend::reap(Dispatcher& dispatcher) {
  for (auto& slot : slots_) {
    if (!slot) continue;
    int status = 0;
    const pid_t reaped = ::waitpid(slot->pid, &status, WNOHANG);
    if (reaped != slot->pid) continue;
    ::kill(-slot->pid, SIGKILL);  // anything the worker left in its group
    AttemptEnd end = attempt_end_of_wait_status(
        status, std::chrono::duration<double>(std::chrono::steady_clock::now() - slot->start).count());
    if (slot->stopped) {
      end.kind = AttemptEnd::Kind::killed_by_stop;
    } else if (slot->timed_out) {
      end.kind = AttemptEnd::Kind::timed_out;
    }
    const Attempt attempt = slot->attempt;
    slot.reset();
    dispatcher.ended(attempt, end);
    if (dispatcher.aborted() || dispatcher.storage_failed()) kill_all(true);
  }
}

void LocalBackend::kill_all(bool stopped) {
  for (auto& slot : slots_) {
    if (!slot) continue;
    slot->stopped = slot->stopped || stopped;
    ::kill(-slot->pid, SIGKILL);
  }
}

void LocalBackend::supervise(Dispatcher& dispatcher) {
  const auto now = std::chrono::steady_clock::now();
  const double timeout = dispatcher.timeout_s();
  for (auto& slot : slots_) {
    if (!slot || slot->timed_out || slot->stopped) continue;
    if (std::chrono::duration<double>(now - slot->start).count() > timeout) {
      slot->timed_out = true;
      ::kill(-slot->pid, SIGKILL);
    }
  }
  if (kill_deadline_ && now >= *kill_deadline_) kill_all(true);
  if (now - last_progress_ >= std::chrono::milliseconds(500)) {
    last_progress_ = now;
    dispatcher.print_progress_line();
    dispatcher.write_progress("running");
  }
}

void LocalBackend::run(Dispatcher& dispatcher) {
  const std::size_t workers = dispatcher.settings().workers;
  slots_.assign(workers, std::nullopt);
  memory_limit_bytes_ = dispatcher.settings().memory_limit_bytes > 0
                            ? dispatcher.settings().memory_limit_bytes
                            : default_memory_limit(workers);
  asio::io_context io;
  asio::signal_set children(io, SIGCHLD);
  asio::signal_set stops(io, SIGINT, SIGTERM);
  asio::steady_timer timer(io);
  const auto finish_if_done = [&] {
    if (dispatcher.done()) io.stop();
  };
  std::function<void(const boost::system::error_code&, int)> on_child =
      [&](const boost::system::error_code& error, int) {
        if (error) return;
        reap(dispatcher);
        fill(dispatcher);
        dispatcher.print_progress_line();
        finish_if_done();
        children.async_wait(on_child);
      };
  std::function<void(const boost::system::error_code&, int)> on_stop =
      [&](const boost::system::error_code& error, int signal_number) {
        if (error) return;
        if (dispatcher.interrupted()) {
          kill_all(true);  // a second signal: do not wait for the grace period
        } else {
          dispatcher.request_stop(signal_number == SIGINT ? "SIGINT" : "SIGTERM");
          kill_deadline_ = std::chrono::steady_clock::now() +
                           std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(dispatcher.settings().grace_s));
          if (::isatty(STDERR_FILENO) != 0)
            std::fprintf(stderr,
                         "\nstopping: waiting up to %g s for running runs (signal again to kill them now)\n",
                         dispatcher.settings().grace_s);
        }
        finish_if_done();
        stops.async_wait(on_stop);
      };
  std::function<void(const boost::system::error_code&)> on_tick =
      [&](const boost::system::error_code& error) {
        if (error) return;
        reap(dispatcher);
        supervise(dispatcher);
        fill(dispatcher);
        finish_if_done();
        timer.expires_after(std::chrono::milliseconds(100));
        timer.async_wait(on_tick);
      };
  children.async_wait(on_child);
  stops.async_wait(on_stop);
  timer.expires_after(std::chrono::milliseconds(100));
  timer.async_wait(on_tick);
  fill(dispatcher);
  if (dispatcher.done()) return;
  io.run();
}

}  // namespace

std::uint64_t default_memory_limit(std::size_t workers) {
#if defined(__SANITIZE_ADDRESS__)
  (void)workers;
  return 0;  // AddressSanitizer reserves terabytes of address space: RLIMIT_AS would stop every worker
#else
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page_size <= 0) return 0;
  return static_cast<std::uint64_t>(0.9 * static_cast<double>(pages) * static_cast<double>(page_size) /
                                    static_cast<double>(std::max<std::size_t>(workers, 1)));
#endif
}

long spawn_worker(const fs::path& executable, const fs::path& directory, const Attempt& attempt,
                  const fs::path& log, std::uint64_t memory_limit_bytes) {
  // An attempt that did not count (stopped, storage refused) runs again under its number: Boost.Process
  // opens the log without truncating, so the old text goes first.
  std::error_code ignored;
  fs::remove(log, ignored);
  WorkerProcessSetup setup;
  setup.memory_limit_bytes = memory_limit_bytes;
  setup.driver = ::getpid();
  const std::vector<std::string> args{"worker",    directory.string(),
                                      "--run-id",  std::to_string(attempt.run_id),
                                      "--attempt", std::to_string(attempt.attempt)};
  bp::child child(bp::exe = executable.string(), bp::args = args, (bp::std_out & bp::std_err) > log.string(),
                  bp::std_in < bp::null, setup);
  const pid_t pid = child.id();
  ::setpgid(pid, pid);  // also from the parent, so that a kill right after spawning reaches the group
  child.detach();       // reaped by the caller's waitpid, not by Boost.Process
  return pid;
}

AttemptEnd attempt_end_of_wait_status(int status, double wall_s) {
  AttemptEnd end;
  end.wall_s = wall_s;
  if (WIFSIGNALED(status)) {
    end.kind = AttemptEnd::Kind::signaled;
    end.code = WTERMSIG(status);
  } else {
    end.kind = AttemptEnd::Kind::exited;
    end.code = WEXITSTATUS(status);
  }
  return end;
}

std::unique_ptr<Backend> make_local_backend() {
  return std::make_unique<LocalBackend>();
}

void remove_temporaries(const io::CampaignPaths& paths) {
  for (const fs::path& folder : {paths.root, paths.runs()}) {
    if (!fs::is_directory(folder)) continue;
    for (const auto& entry : fs::directory_iterator(folder)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 1 && name[0] == '.' && name.find(".tmp") != std::string::npos)
        fs::remove(entry.path());
    }
  }
}

namespace {}  // namespace

DirectoryLock::DirectoryLock(const io::CampaignPaths& paths) {
  fd_ = ::open(paths.lock().c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw fs::filesystem_error("open", paths.lock(), std::error_code(errno, std::generic_category()));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw FarmError(paths.root.string() +
                    ": another breakup driver holds this directory (DIR/.lock); wait for it, or see `breakup "
                    "status " +
                    paths.root.string() + "`");
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);
}

namespace {}  // namespace

FarmResult run_campaign_directory(const io::CampaignPaths& paths, const FarmSettings& requested,
                                  Backend& backend, std::unique_ptr<DirectoryLock> lock) {
  if (!lock) lock = std::make_unique<DirectoryLock>(paths);
  const io::CampaignManifest manifest = io::read_manifest(paths);
  io::verify_inputs(paths, manifest);
  const io::CampaignSpec spec = [&] {
    const io::SnapshotReads copies(paths, manifest);
    return io::load_campaign(io::input_copy(paths, manifest, manifest.campaign_file));
  }();
  remove_temporaries(paths);
  fs::create_directories(paths.runs());
  fs::create_directories(paths.logs());
  FarmSettings settings = requested;
  if (settings.workers == 0) settings.workers = std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN));

  Dispatcher dispatcher(paths, manifest, spec.seed, settings);
  const std::uint64_t to_do = dispatcher.scan();
  dispatcher.write_progress("running");
  if (to_do > 0) backend.run(dispatcher);
  const std::string state = dispatcher.aborted()          ? "aborted"
                            : dispatcher.storage_failed() ? "stopped_storage"
                            : dispatcher.interrupted()    ? "interrupted"
                            : dispatcher.halted()         ? "halted"
                                                          : "finished";
  dispatcher.write_progress(state);
  if (::isatty(STDERR_FILENO) != 0) std::fputc('\n', stderr);
  if (to_do > 0) dispatcher.print_progress_line(true);
  const ProgressCounts counts = dispatcher.counts();
  try {
    io::merge_campaign(paths, version());
  } catch (const std::exception& error) {
    // The merge writes a temporary and renames it: the previous campaign.h5 stays whole.
    const bool file_system = dynamic_cast<const fs::filesystem_error*>(&error) != nullptr;
    const std::string storage = io::storage_reason(error.what());
    if (storage.empty() && !file_system) throw;
    // The merge's temporary is gone again, so the state usually fits where the merge did not.
    dispatcher.write_progress("stopped_storage");
    const std::string reason = storage.empty() ? error.what() : "the storage refused a write: " + storage;
    const char* next = counts.ended < counts.total ? "resume" : "merge";
    std::fprintf(stderr,
                 "error: %s not rebuilt, the previous one is kept (%s); %llu of %llu runs have ended: free "
                 "space and run `breakup %s %s`\n",
                 paths.store().c_str(), reason.c_str(), static_cast<unsigned long long>(counts.ended),
                 static_cast<unsigned long long>(counts.total), next, paths.root.c_str());
    return FarmResult::storage_failed;
  }
  std::printf("campaign %s: %llu of %llu runs ended, %llu completed, %llu failed; %s written\n",
              paths.root.c_str(), static_cast<unsigned long long>(counts.ended),
              static_cast<unsigned long long>(counts.total),
              static_cast<unsigned long long>(counts.completed),
              static_cast<unsigned long long>(counts.failed), paths.store().c_str());
  std::fflush(stdout);
  if (dispatcher.storage_failed()) {
    std::fprintf(
        stderr,
        "error: campaign stopped: %s; no attempt was counted: free space and run `breakup resume %s`\n",
        dispatcher.stop_reason().c_str(), paths.root.c_str());
    return FarmResult::storage_failed;
  }
  if (dispatcher.aborted()) {
    std::fprintf(stderr, "error: campaign aborted: %s\n", dispatcher.stop_reason().c_str());
    return FarmResult::aborted;
  }
  if (dispatcher.interrupted()) {
    std::fprintf(stderr, "interrupted (%s): the directory is resumable: breakup resume %s\n",
                 dispatcher.stop_reason().c_str(), paths.root.c_str());
    return FarmResult::interrupted;
  }
  if (dispatcher.halted()) std::fprintf(stderr, "halted: %s\n", dispatcher.stop_reason().c_str());
  return counts.failed > 0 || dispatcher.halted() ? FarmResult::runs_failed : FarmResult::completed;
}

}  // namespace breakup::campaign
