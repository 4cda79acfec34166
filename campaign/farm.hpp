#pragma once
// The campaign driver: which run to start next, what an ended attempt means, retries, halting, the journal
// and the progress report (class Dispatcher, no processes, no physics), and the backends that start attempts
// somewhere and report how they ended (class Backend: local worker processes here, MPI ranks in
// campaign/mpi_backend.hpp). reference/campaign.md §B3 is the protocol.
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/campaign_store.hpp"

namespace breakup::campaign {

/// Exit codes of `breakup worker` (the worker -> driver protocol).
inline constexpr int kWorkerCompleted = 0;         ///< run file committed, status completed
inline constexpr int kWorkerSimulationFailed = 1;  ///< run file committed with a failure status: not retried
inline constexpr int kWorkerBadInput = 2;          ///< configuration error: the campaign stops
inline constexpr int kWorkerOutOfMemory = 3;       ///< allocation failed under the memory limit: retried
/// The storage refused a write (full disk, quota, I/O error, file-size limit): the campaign stops dispatching
/// and the attempt does not count.
inline constexpr int kWorkerStorageFailed = 4;

/// The farm cannot run a directory as asked (another driver holds it, too few MPI ranks): nothing was run.
struct FarmError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// How a campaign directory's session ended (the command line maps it to an exit code).
enum class FarmResult {
  completed,       ///< every run of the session completed
  runs_failed,     ///< some runs failed, or dispatch halted on too many failures
  aborted,         ///< a worker reported bad input: the campaign stopped
  storage_failed,  ///< the storage refused a write (the run files or campaign.h5): stopped, resumable
  interrupted,     ///< stopped by SIGINT/SIGTERM: resumable
};

/// How the farm runs attempts.
struct FarmSettings {
  std::size_t workers = 0;           ///< [1] concurrent worker processes, 0 = number of cores
  int max_attempts = 3;              ///< [1] attempts of a run that fails transiently
  double run_timeout_s = 3600.0;     ///< [s] hard cap on one attempt
  double timeout_factor = 50.0;      ///< [1] once 5 runs completed: timeout = factor x their median wall time
  double min_timeout_s = 5.0;        ///< [s] the median-based timeout is never shorter
  double halt_fail_fraction = 0.05;  ///< [1] dispatch stops when failed / ended runs exceeds this ...
  std::uint64_t halt_min_ended = 50;     ///< [1] ... once this many runs ended
  double grace_s = 10.0;                 ///< [s] SIGINT/SIGTERM: running attempts may finish this long
  std::uint64_t memory_limit_bytes = 0;  ///< [B] RLIMIT_AS of each worker, 0 = 90 % of RAM / workers
  bool retry_exhausted = false;          ///< give runs that used up their attempts another round
  double progress_interval_s = 30.0;     ///< [s] stderr not a terminal: a progress line this often, 0 = none
  std::filesystem::path executable;      ///< the `breakup` binary the workers run
};

/// The run ids a directory is responsible for, in ascending order: a slice [first, end) or an explicit list.
class RunSet {
 public:
  explicit RunSet(const io::CampaignManifest& manifest);
  std::uint64_t size() const;
  /// The first id of the set >= `id`, or nullopt.
  std::optional<std::uint64_t> first_at_or_after(std::uint64_t id) const;

 private:
  std::uint64_t first_ = 0;
  std::uint64_t end_ = 0;
  std::vector<std::uint64_t> only_;
};

/// One attempt of one run.
struct Attempt {
  std::uint64_t run_id = 0;
  int attempt = 1;  ///< 1-based
};

/// How a worker process ended, as a backend observed it.
struct AttemptEnd {
  enum class Kind { exited, signaled, timed_out, killed_by_stop };
  Kind kind = Kind::exited;
  int code = 0;         ///< exit code or signal number
  double wall_s = 0.0;  ///< [s] spawn to reap
};

/// Counts shown by the progress line, progress.json and `breakup status`.
struct ProgressCounts {
  std::uint64_t total = 0;      ///< runs in the directory's set
  std::uint64_t ended = 0;      ///< runs with a final outcome (completed, failed, exhausted)
  std::uint64_t completed = 0;  ///< of which completed
  std::uint64_t failed = 0;     ///< of which failed (simulation failure or attempts exhausted)
  std::uint64_t running = 0;
  double runs_per_s = 0.0;  ///< [1/s] this session
  double eta_s = -1.0;      ///< [s] -1 while unknown
};

/// The backend-independent driver logic. A backend asks next() for work whenever it has a free slot and
/// reports every end through ended(); it stops when done() is true.
class Dispatcher {
 public:
  Dispatcher(io::CampaignPaths paths, const io::CampaignManifest& manifest, std::uint64_t seed,
             FarmSettings settings);

  /// Validates every existing run file of the set (removing invalid ones) and counts what is done. Returns
  /// the number of runs still to do.
  std::uint64_t scan();

  std::optional<Attempt> next();
  void started(const Attempt& attempt, long pid);
  void ended(const Attempt& attempt, const AttemptEnd& end);

  /// SIGINT/SIGTERM: no new attempts.
  void request_stop(const std::string& reason);
  bool stopping() const { return stop_requested_ || halted_ || aborted_ || storage_failed_; }
  bool done() const { return running_ == 0 && (stopping() || !has_work()); }

  /// [s] the current per-attempt timeout.
  double timeout_s() const;
  const FarmSettings& settings() const { return settings_; }
  const io::CampaignPaths& paths() const { return paths_; }
  /// DIR/logs/run_<k>.attempt_<a>.log: the worker's stdout and stderr (removed when the run completes).
  std::filesystem::path log_file(const Attempt& attempt) const;

  ProgressCounts counts() const;
  /// Rewrites progress.json (state: "running", "finished", "interrupted", "halted", "aborted").
  void write_progress(const std::string& state) const;
  /// Prints the progress line in place on a terminal; otherwise (Slurm, redirected) one line every
  /// settings().progress_interval_s (none when 0), and always when `final` (the session's last).
  void print_progress_line(bool final = false) const;

  bool interrupted() const { return stop_requested_; }
  bool halted() const { return halted_; }
  bool aborted() const { return aborted_; }
  /// A worker could not write (kWorkerStorageFailed): stop, count nothing, resume once there is space.
  bool storage_failed() const { return storage_failed_; }
  const std::string& stop_reason() const { return stop_reason_; }

 private:
  bool has_work() const;
  void record_final(bool failed);
  /// Removes run `run_id`'s hidden temporaries in DIR/runs (a worker killed or refused while writing).
  void remove_run_temporaries(std::uint64_t run_id) const;

  io::CampaignPaths paths_;
  RunSet set_;
  std::uint64_t seed_;
  FarmSettings settings_;
  io::Journal journal_;
  int attempt_limit(std::uint64_t run_id) const;

  std::map<std::uint64_t, io::FailureHistory> failures_;  ///< only runs with failed attempts
  std::map<std::uint64_t, int> extended_limits_;          ///< retry_exhausted: runs given another round
  std::set<std::uint64_t> retries_;                       ///< runs waiting for another attempt
  std::optional<std::uint64_t> cursor_;                   ///< next never-tried id of the set
  std::deque<double> recent_wall_s_;                      ///< last completed wall times (timeout median)
  std::uint64_t ended_ = 0, completed_ = 0, failed_ = 0, running_ = 0, ended_this_session_ = 0;
  std::chrono::steady_clock::time_point session_start_ = std::chrono::steady_clock::now();
  bool stop_requested_ = false, halted_ = false, aborted_ = false, storage_failed_ = false;
  std::string stop_reason_;
  mutable bool progress_write_failed_ = false;  ///< warned once about progress.json
  mutable std::chrono::steady_clock::time_point last_line_ = session_start_;  ///< last line off a terminal
};

/// Where attempts run. run() returns when dispatcher.done().
class Backend {
 public:
  virtual ~Backend() = default;
  virtual void run(Dispatcher& dispatcher) = 0;
};

/// DIR/logs/run_<k>.attempt_<a>.log: an attempt's stdout and stderr.
std::filesystem::path attempt_log_file(const io::CampaignPaths& paths, const Attempt& attempt);

/// 90 % of this machine's RAM / `workers` (0 under AddressSanitizer, which reserves terabytes of address
/// space): the default RLIMIT_AS of a worker.
std::uint64_t default_memory_limit(std::size_t workers);

/// Starts `executable worker DIR --run-id K --attempt A` with Boost.Process in its own process group, with
/// PR_SET_PDEATHSIG = SIGKILL and RLIMIT_AS = `memory_limit_bytes` (0: none), stdout and stderr to `log`.
/// Returns its pid; the caller reaps it with waitpid and ends its group with kill(-pid, ...).
long spawn_worker(const std::filesystem::path& executable, const std::filesystem::path& directory,
                  const Attempt& attempt, const std::filesystem::path& log, std::uint64_t memory_limit_bytes);

/// How an attempt ended, from its waitpid status.
AttemptEnd attempt_end_of_wait_status(int status, double wall_s);

/// Worker processes on this machine: `breakup worker DIR --run-id K --attempt A`, spawned by Boost.Process in
/// their own process group (PR_SET_PDEATHSIG, RLIMIT_AS), supervised from one Boost.Asio loop (SIGCHLD +
/// waitpid, a 100 ms timer for timeouts and progress, SIGINT/SIGTERM).
std::unique_ptr<Backend> make_local_backend();

/// Removes the temporaries a killed driver or worker may leave (hidden ".*.tmp*" files in DIR and DIR/runs).
void remove_temporaries(const io::CampaignPaths& paths);

/// An exclusive flock on DIR/.lock (created, DIR must exist): one driver per directory, from before planning
/// to the end of the run. Throws FarmError saying that another breakup driver holds it.
class DirectoryLock {
 public:
  explicit DirectoryLock(const io::CampaignPaths& paths);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

/// Runs the directory's remaining attempts through `backend`, then merges campaign.h5, and says how the
/// session ended (the reason printed on stderr). `lock`: the directory's lock when the caller
/// (plan_directory) already holds it; else it is taken here.
FarmResult run_campaign_directory(const io::CampaignPaths& paths, const FarmSettings& settings,
                                  Backend& backend, std::unique_ptr<DirectoryLock> lock = nullptr);

}  // namespace breakup::campaign
