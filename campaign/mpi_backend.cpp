#include "campaign/mpi_backend.hpp"

#define OMPI_SKIP_MPICXX 1  // the C API only
#include <mpi.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace breakup::campaign {

namespace fs = std::filesystem;

namespace {

// Message tags (reference/campaign.md §B4). Rank 0 -> serving rank: work, kill, stop; back: started, done.
constexpr int kTagWork = 1;     ///< WorkHeader + the campaign directory's path
constexpr int kTagKill = 2;     ///< empty: kill the running attempt's process group
constexpr int kTagStop = 3;     ///< empty: kill what runs, leave serve_attempts
constexpr int kTagStarted = 4;  ///< std::int64_t: the worker process's pid
constexpr int kTagDone = 5;     ///< DoneMessage

struct WorkHeader {
  std::uint64_t run_id = 0;
  std::uint64_t memory_limit_bytes = 0;  ///< [B] 0: the serving rank's default for its machine
  std::int32_t attempt = 1;
};

struct DoneMessage {
  std::int32_t signaled = 0;  ///< 1: `code` is a signal number, 0: an exit code
  std::int32_t code = 0;
  double wall_s = 0.0;  ///< [s] spawn to reap on the serving rank
};

/// Supervision tick of both sides' polling loops: MPI's blocking receives spin, which would take a core
/// from the workers on an oversubscribed machine.
void pause_one_tick() {
  const timespec tick{0, 1'000'000};
  ::nanosleep(&tick, nullptr);
}

void send_empty(int destination, int tag) {
  MPI_Send(nullptr, 0, MPI_BYTE, destination, tag, MPI_COMM_WORLD);
}

/// A pending message from `source` (MPI_ANY_SOURCE allowed) with any tag, received into `bytes`.
std::optional<MPI_Status> receive_if_pending(int source, std::vector<char>& bytes) {
  int pending = 0;
  MPI_Status status;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &pending, &status);
  if (pending == 0) return std::nullopt;
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  bytes.resize(static_cast<std::size_t>(count));
  MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return status;
}

template <class Value>
Value decode(const std::vector<char>& bytes) {
  Value value{};
  std::memcpy(&value, bytes.data(), std::min(bytes.size(), sizeof(Value)));
  return value;
}

volatile std::sig_atomic_t stop_signals = 0;
volatile std::sig_atomic_t last_stop_signal = 0;

extern "C" void count_stop_signal(int signal_number) {
  last_stop_signal = signal_number;
  stop_signals = stop_signals + 1;
}

/// SIGINT/SIGTERM counted for the life of the scheduler loop, the previous handlers restored after.
class StopSignals {
 public:
  StopSignals() {
    stop_signals = 0;
    struct sigaction action {};
    action.sa_handler = count_stop_signal;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, &previous_int_);
    ::sigaction(SIGTERM, &action, &previous_term_);
  }
  ~StopSignals() {
    ::sigaction(SIGINT, &previous_int_, nullptr);
    ::sigaction(SIGTERM, &previous_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction previous_int_ {};
  struct sigaction previous_term_ {};
};

class MpiBackend final : public Backend {
 public:
  explicit MpiBackend(MpiSession& session) : session_(session) {}
  void run(Dispatcher& dispatcher) override;

 private:
  /// What one serving rank does.
  struct Busy {
    Attempt attempt;
    std::chrono::steady_clock::time_point start;
    bool started = false;  ///< its started message arrived
    bool timed_out = false;
    bool stopped = false;
  };

  bool dispatch(Dispatcher& dispatcher);
  bool receive(Dispatcher& dispatcher);
  void supervise(Dispatcher& dispatcher);
  void kill(int rank, bool stopped);
  void kill_all(bool stopped);
  std::size_t busy_count() const;

  MpiSession& session_;
  std::vector<std::optional<Busy>> ranks_;  ///< index = rank; 0 stays empty
  std::optional<std::chrono::steady_clock::time_point> kill_deadline_;
  std::chrono::steady_clock::time_point last_progress_;
  int signals_seen_ = 0;
};

std::size_t MpiBackend::busy_count() const {
  std::size_t count = 0;
  for (const auto& busy : ranks_) count += busy ? 1 : 0;
  return count;
}

void MpiBackend::kill(int rank, bool stopped) {
  Busy& busy = *ranks_[static_cast<std::size_t>(rank)];
  const bool already = busy.stopped || busy.timed_out;
  busy.stopped = busy.stopped || stopped;
  if (!already) send_empty(rank, kTagKill);
}

void MpiBackend::kill_all(bool stopped) {
  for (std::size_t rank = 1; rank < ranks_.size(); ++rank)
    if (ranks_[rank]) kill(static_cast<int>(rank), stopped);
}

bool MpiBackend::dispatch(Dispatcher& dispatcher) {
  bool sent = false;
  for (std::size_t rank = 1; rank < ranks_.size(); ++rank) {
    if (ranks_[rank]) continue;
    const std::optional<Attempt> attempt = dispatcher.next();
    if (!attempt) break;
    WorkHeader header;
    header.run_id = attempt->run_id;
    header.attempt = attempt->attempt;
    header.memory_limit_bytes = dispatcher.settings().memory_limit_bytes;
    const std::string directory = dispatcher.paths().root.string();
    std::vector<char> bytes(sizeof header + directory.size());
    std::memcpy(bytes.data(), &header, sizeof header);
    std::memcpy(bytes.data() + sizeof header, directory.data(), directory.size());
    MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, static_cast<int>(rank), kTagWork,
             MPI_COMM_WORLD);
    ranks_[rank] = Busy{*attempt, std::chrono::steady_clock::now()};
    sent = true;
  }
  return sent;
}

bool MpiBackend::receive(Dispatcher& dispatcher) {
  std::vector<char> bytes;
  bool received = false;
  while (const std::optional<MPI_Status> status = receive_if_pending(MPI_ANY_SOURCE, bytes)) {
    received = true;
    std::optional<Busy>& busy = ranks_[static_cast<std::size_t>(status->MPI_SOURCE)];
    if (!busy) continue;
    if (status->MPI_TAG == kTagStarted) {
      busy->started = true;
      dispatcher.started(busy->attempt, static_cast<long>(decode<std::int64_t>(bytes)));
      continue;
    }
    if (status->MPI_TAG != kTagDone) continue;
    const DoneMessage done = decode<DoneMessage>(bytes);
    AttemptEnd end;
    end.wall_s = done.wall_s;
    end.code = done.code;
    end.kind = busy->stopped     ? AttemptEnd::Kind::killed_by_stop
               : busy->timed_out ? AttemptEnd::Kind::timed_out
               : done.signaled   ? AttemptEnd::Kind::signaled
                                 : AttemptEnd::Kind::exited;
    const Attempt attempt = busy->attempt;
    busy.reset();
    dispatcher.ended(attempt, end);
    if (dispatcher.aborted()) kill_all(true);
  }
  return received;
}

void MpiBackend::supervise(Dispatcher& dispatcher) {
  const auto now = std::chrono::steady_clock::now();
  if (stop_signals != signals_seen_) {
    signals_seen_ = stop_signals;
    if (dispatcher.interrupted()) {
      kill_all(true);  // a second signal: do not wait for the grace period
    } else {
      dispatcher.request_stop(last_stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
      kill_deadline_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(dispatcher.settings().grace_s));
    }
  }
  const double timeout = dispatcher.timeout_s();
  for (std::size_t rank = 1; rank < ranks_.size(); ++rank) {
    std::optional<Busy>& busy = ranks_[rank];
    if (!busy || busy->timed_out || busy->stopped) continue;
    if (std::chrono::duration<double>(now - busy->start).count() > timeout) {
      send_empty(static_cast<int>(rank), kTagKill);
      busy->timed_out = true;
    }
  }
  if (kill_deadline_ && now >= *kill_deadline_) kill_all(true);
  if (now - last_progress_ >= std::chrono::milliseconds(500)) {
    last_progress_ = now;
    dispatcher.print_progress_line();
    dispatcher.write_progress("running");
  }
}

void MpiBackend::run(Dispatcher& dispatcher) {
  const StopSignals signals;
  ranks_.assign(static_cast<std::size_t>(session_.size()), std::nullopt);
  while (!(dispatcher.done() && busy_count() == 0)) {
    const bool sent = dispatch(dispatcher);
    const bool received = receive(dispatcher);
    supervise(dispatcher);
    if (!sent && !received) pause_one_tick();
  }
}

}  // namespace

MpiSession::MpiSession() {
  MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm node;  // collective: every rank takes part
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &ranks_on_node_);
  MPI_Comm_free(&node);
}

void MpiSession::release_serving_ranks() {
  if (rank_ != 0 || released_) return;
  released_ = true;
  for (int rank = 1; rank < size_; ++rank) send_empty(rank, kTagStop);
}

MpiSession::~MpiSession() {
  release_serving_ranks();
  MPI_Finalize();
}

std::unique_ptr<Backend> make_mpi_backend(MpiSession& session) {
  if (session.size() < 2)
    throw FarmError(
        "--backend mpi needs at least 2 MPI ranks (rank 0 schedules, the others run): mpirun -np K "
        "with K >= 2");
  return std::make_unique<MpiBackend>(session);
}

void serve_attempts(MpiSession& session) {
  const std::uint64_t node_memory_limit =
      default_memory_limit(static_cast<std::size_t>(session.ranks_on_node()));
  const fs::path executable = fs::read_symlink("/proc/self/exe");

  std::vector<char> bytes;
  while (true) {
    const std::optional<MPI_Status> status = receive_if_pending(0, bytes);
    if (!status) {
      pause_one_tick();
      continue;
    }
    if (status->MPI_TAG == kTagStop) return;
    if (status->MPI_TAG != kTagWork) continue;  // a kill that crossed the attempt's done message
    const WorkHeader header = decode<WorkHeader>(bytes);
    const io::CampaignPaths paths{std::string(bytes.begin() + sizeof header, bytes.end())};
    const Attempt attempt{header.run_id, header.attempt};
    const auto start = std::chrono::steady_clock::now();
    std::int64_t pid = 0;
    DoneMessage done;
    try {
      pid = spawn_worker(executable, paths.root, attempt, attempt_log_file(paths, attempt),
                         header.memory_limit_bytes > 0 ? header.memory_limit_bytes : node_memory_limit);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "rank %d: cannot start run %llu: %s\n", session.rank(),
                   static_cast<unsigned long long>(attempt.run_id), error.what());
      done.code = 127;  // like a shell's "cannot execute": a transient failure, retried
    }
    MPI_Send(&pid, static_cast<int>(sizeof pid), MPI_BYTE, 0, kTagStarted, MPI_COMM_WORLD);
    bool stop = false;
    while (pid > 0) {
      int wait_status = 0;
      if (::waitpid(static_cast<pid_t>(pid), &wait_status, WNOHANG) == pid) {
        ::kill(static_cast<pid_t>(-pid), SIGKILL);  // anything the worker left in its group
        const AttemptEnd end = attempt_end_of_wait_status(
            wait_status, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        done.signaled = end.kind == AttemptEnd::Kind::signaled ? 1 : 0;
        done.code = end.code;
        done.wall_s = end.wall_s;
        break;
      }
      if (const std::optional<MPI_Status> order = receive_if_pending(0, bytes)) {
        if (order->MPI_TAG == kTagKill || order->MPI_TAG == kTagStop)
          ::kill(static_cast<pid_t>(-pid), SIGKILL);
        stop = stop || order->MPI_TAG == kTagStop;
        continue;
      }
      pause_one_tick();
    }
    if (stop) return;
    MPI_Send(&done, static_cast<int>(sizeof done), MPI_BYTE, 0, kTagDone, MPI_COMM_WORLD);
  }
}

}  // namespace breakup::campaign
