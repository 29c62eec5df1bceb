// regiontrack_mpi.so: the one file of regiontrack that makes MPI calls (see app/study/cluster.h),
// loaded by the binary only under mpirun/srun. Exports nothing but the factory.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <type_traits>

#include "app/study/cluster.h"

#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

namespace rt {
namespace {

constexpr int kTagRequest = 1;  // worker -> 0: int, how many tasks
constexpr int kTagTasks = 2;    // 0 -> worker: int64 task ids (none: exhausted)
constexpr int kTagResult = 3;   // worker -> 0: chars, one journal line

class MpiCluster : public Cluster {
 public:
  MpiCluster() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm local;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local);
    MPI_Comm_size(local, &local_size_);
    MPI_Comm_free(&local);
  }
  ~MpiCluster() override { MPI_Finalize(); }

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int local_size() const override { return local_size_; }

  void Broadcast(std::string& text) override {
    unsigned long long length = text.size();
    MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
    text.resize(length);
    MPI_Bcast(text.data(), static_cast<int>(length), MPI_CHAR, 0, MPI_COMM_WORLD);
  }

  [[noreturn]] void Abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }

  std::vector<int64_t> RequestTasks(int count) override {
    MPI_Send(&count, 1, MPI_INT, 0, kTagRequest, MPI_COMM_WORLD);
    MPI_Status status;
    MPI_Probe(0, kTagTasks, MPI_COMM_WORLD, &status);
    int n = 0;
    MPI_Get_count(&status, MPI_INT64_T, &n);
    std::vector<int64_t> tasks(static_cast<size_t>(n));
    MPI_Recv(tasks.data(), n, MPI_INT64_T, 0, kTagTasks, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return tasks;
  }

  void SendResult(const std::string& line) override {
    MPI_Send(line.data(), static_cast<int>(line.size()), MPI_CHAR, 0, kTagResult, MPI_COMM_WORLD);
  }

  std::optional<Message> Poll() override {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return std::nullopt;
    Message message;
    message.source = status.MPI_SOURCE;
    if (status.MPI_TAG == kTagRequest) {
      message.is_request = true;
      MPI_Recv(&message.count, 1, MPI_INT, status.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
    } else {
      int n = 0;
      MPI_Get_count(&status, MPI_CHAR, &n);
      message.line.resize(static_cast<size_t>(n));
      MPI_Recv(message.line.data(), n, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
    }
    return message;
  }

  void SendTasks(int rank, const std::vector<int64_t>& tasks) override {
    MPI_Send(tasks.data(), static_cast<int>(tasks.size()), MPI_INT64_T, rank, kTagTasks,
             MPI_COMM_WORLD);
  }

 private:
  int rank_ = 0, size_ = 1, local_size_ = 1;
};

}  // namespace
}  // namespace rt

extern "C" __attribute__((visibility("default"))) rt::Cluster* regiontrack_create_mpi_cluster(
    char* error, std::size_t error_size) {
  try {
    return new rt::MpiCluster();
  } catch (const std::exception& e) {
    std::snprintf(error, error_size, "%s", e.what());
  } catch (...) {
    std::snprintf(error, error_size, "%s", "MPI could not be started");
  }
  return nullptr;
}

static_assert(std::is_same_v<decltype(&regiontrack_create_mpi_cluster), rt::CreateMpiClusterFn>,
              "the factory must match what StartCluster calls");
