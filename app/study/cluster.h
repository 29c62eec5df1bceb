#pragma once
/// The processes of a batch study: one process, or the ranks of an MPI job.
///
/// Every MPI call of regiontrack lives in app/study/cluster_mpi.cpp, behind this interface; it is
/// compiled with MPI when CMake finds it (REGIONTRACK_HAVE_MPI) and MPI is started only when
/// the process was launched by mpirun/srun, so a plain `regiontrack batch` never needs MPI.
///
/// Protocol (rank 0 is the coordinator and also computes): a worker rank asks rank 0 for up to
/// k task ids when k of its threads are free, rank 0 answers with at most k ids (none: the
/// study is exhausted), and the worker sends every finished task back as one journal line.
/// All MPI calls are made by the main thread of each rank (MPI_THREAD_FUNNELED).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rt {

class Cluster {
 public:
  virtual ~Cluster() = default;
  virtual int rank() const { return 0; }
  virtual int size() const { return 1; }
  /// Ranks on this machine (to share its cores between them).
  virtual int local_size() const { return 1; }
  /// Rank 0's `text` on every rank.
  virtual void Broadcast(std::string& text) { (void)text; }
  /// Ends every rank of the job at once (a worker that cannot take part).
  [[noreturn]] virtual void Abort(int code);

  // worker ranks
  /// Asks rank 0 for up to `count` task ids; blocks. Empty: no work is left.
  virtual std::vector<int64_t> RequestTasks(int count);
  /// Sends a finished task (a journal line) to rank 0.
  virtual void SendResult(const std::string& line);

  // rank 0
  struct Message {
    int source = 0;
    bool is_request = false;  ///< true: wants `count` tasks; false: a result `line`
    int count = 0;
    std::string line;
  };
  /// A message from a worker, if one is waiting (does not block).
  virtual std::optional<Message> Poll() { return std::nullopt; }
  /// Answers a request.
  virtual void SendTasks(int rank, const std::vector<int64_t>& tasks);
};

/// True when the environment says that mpirun or srun started this process
/// (OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK is set).
bool LaunchedByMpirun();
/// The rank the launcher gave this process (0 when not launched by mpirun), known before MPI
/// starts: only rank 0 prints.
int LauncherRank();
/// Whether this binary was built with MPI.
bool BuiltWithMpi();

/// The MPI job when launched by mpirun and built with MPI, a single process otherwise.
/// Throws std::runtime_error when launched as one of several ranks without MPI support (the
/// ranks would each run the whole study into the same directory).
std::unique_ptr<Cluster> StartCluster();

}  // namespace rt
