// The processes of a study: one, or the ranks of an MPI job through the module
// regiontrack_mpi.so (app/study/cluster_mpi.cpp), loaded only under mpirun/srun.
#include "app/study/cluster.h"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "app/common/module_loader.h"
#include "core/environment.h"

namespace rt {
namespace {

const char* Env(const char* name) {
  const char* value = std::getenv(name);
  return value && *value ? value : nullptr;
}

/// A rank the launcher set (an integer >= 0; anything else throws EnvironmentError).
int EnvInt(const char* name, int fallback) {
  if (!Env(name)) return fallback;
  return static_cast<int>(*EnvCount(name, INT32_MAX));
}

}  // namespace

bool LaunchedByMpirun() {
  return Env("OMPI_COMM_WORLD_SIZE") || Env("PMIX_RANK") || Env("PMI_RANK");
}

int LauncherRank() {
  if (!LaunchedByMpirun()) return 0;
  return EnvInt("OMPI_COMM_WORLD_RANK", EnvInt("PMIX_RANK", EnvInt("PMI_RANK", 0)));
}

bool BuiltWithMpi() {
#ifdef REGIONTRACK_HAVE_MPI
  return true;
#else
  return false;
#endif
}

std::unique_ptr<Cluster> StartCluster() {
  if (!LaunchedByMpirun()) return std::make_unique<Cluster>();
#ifdef REGIONTRACK_HAVE_MPI
  // RTLD_GLOBAL: Open MPI dlopens components of its own that expect libmpi's symbols
  const auto create = reinterpret_cast<CreateMpiClusterFn>(LoadModuleSymbol(
      kMpiModule, kMpiClusterFactory, true, "MPI (regiontrack batch under mpirun)"));
  char error[1024] = "";
  std::unique_ptr<Cluster> cluster(create(error, sizeof error));
  if (!cluster) throw std::runtime_error(error);
  return cluster;
#else
  const int size = EnvInt("OMPI_COMM_WORLD_SIZE", EnvInt("PMI_SIZE", EnvInt("SLURM_NTASKS", 1)));
  if (size > 1)
    throw std::runtime_error(
        "launched by mpirun as one of several ranks, but this regiontrack was built without MPI "
        "(install libopenmpi-dev and reconfigure); run `regiontrack batch` without mpirun");
  return std::make_unique<Cluster>();
#endif
}

}  // namespace rt
