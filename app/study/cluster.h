#pragma once
/// The processes of a batch study: one process, or the ranks of an MPI job.
///
/// Every MPI call of regiontrack lives in app/study/cluster_mpi.cpp, behind this interface (no
/// MPI types). It is built, when CMake finds MPI, as the module regiontrack_mpi.so, which the
/// binary loads (app/common/module_loader.h) only when the process was launched by mpirun/srun:
/// a plain `regiontrack batch`, and every other command, never maps Open MPI's libraries.
///
/// Protocol (rank 0 is the coordinator and also computes): a worker rank asks rank 0 for up to
/// k task ids when k of its threads are free, rank 0 answers with at most k ids (none: the
/// study is exhausted), and the worker sends every finished task back as one journal line.
/// All MPI calls are made by the main thread of each rank (MPI_THREAD_FUNNELED).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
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
  [[noreturn]] virtual void Abort(int code) { std::exit(code); }

  // worker ranks
  /// Asks rank 0 for up to `count` task ids; blocks. Empty: no work is left.
  virtual std::vector<int64_t> RequestTasks(int count) {
    (void)count;
    std::abort();  // a single process has no coordinator to ask: a programming error
  }
  /// Sends a finished task (a journal line) to rank 0.
  virtual void SendResult(const std::string& line) {
    (void)line;
    std::abort();
  }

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
  virtual void SendTasks(int rank, const std::vector<int64_t>& tasks) {
    (void)rank;
    (void)tasks;
    std::abort();
  }
};

/// True when the environment says that mpirun or srun started this process
/// (OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK is set).
bool LaunchedByMpirun();
/// The rank the launcher gave this process (0 when not launched by mpirun), known before MPI
/// starts: only rank 0 prints.
int LauncherRank();
/// Whether this binary was built with MPI (its module regiontrack_mpi.so).
bool BuiltWithMpi();

/// The MPI module's one export: the job's Cluster (MPI_Init_thread, FUNNELED), or null with the
/// reason in `error` (at most error_size bytes, NUL-terminated).
using CreateMpiClusterFn = Cluster* (*)(char* error, std::size_t error_size);
inline constexpr const char* kMpiModule = "regiontrack_mpi.so";
inline constexpr const char* kMpiClusterFactory = "regiontrack_create_mpi_cluster";

/// The MPI job when launched by mpirun and built with MPI, a single process otherwise.
/// Throws std::runtime_error when launched as one of several ranks without MPI support (the
/// ranks would each run the whole study into the same directory), ModuleError
/// (app/common/module_loader.h) when the MPI module cannot be loaded.
std::unique_ptr<Cluster> StartCluster();

}  // namespace rt
