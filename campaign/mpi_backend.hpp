#pragma once
// The MPI backend (issue 5 §5, reference/campaign.md §B4): `mpirun -np K breakup campaign ... --backend mpi`.
// Rank 0 runs the Dispatcher and no physics; ranks 1..K-1 each run one attempt at a time as a child process
// (`breakup worker ...`, the local backend's spawn: a crashing run cannot take the MPI job down) and report
// how it ended. Same run files, journal and campaign.h5 as the local backend.
#include <memory>

#include "campaign/farm.hpp"

namespace breakup::campaign {

/// MPI_Init on construction, MPI_Finalize on destruction. On rank 0 the destructor first releases the
/// serving ranks (also when rank 0 leaves by an exception, e.g. bad input), so the job never hangs.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Ranks on this machine (the default memory limit shares its RAM among them).
  int ranks_on_node() const { return ranks_on_node_; }
  /// Rank 0: tells every other rank to return from serve_attempts (once).
  void release_serving_ranks();

 private:
  int rank_ = 0;
  int size_ = 1;
  int ranks_on_node_ = 1;
  bool released_ = false;
};

/// Rank 0's backend: one attempt in flight per rank 1..K-1, timeouts and SIGINT/SIGTERM handled here (a kill
/// message makes the rank kill its child's process group). FarmError with fewer than 2 ranks.
std::unique_ptr<Backend> make_mpi_backend(MpiSession& session);

/// Ranks 1..K-1: runs the attempts rank 0 sends until it releases them.
void serve_attempts(MpiSession& session);

}  // namespace breakup::campaign
