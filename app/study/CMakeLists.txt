# regiontrack_study: `regiontrack batch`, Monte-Carlo studies: scheduling on threads and, when MPI
# is found, over MPI ranks (cluster_mpi.cpp is the only file with MPI calls: the module
# regiontrack_mpi.so, loaded only under mpirun/srun), the fsynced journal and resume,
# statistics, the study's outputs. Journal lines are sealed with SHA-256 (OpenSSL, as the
# output writer's manifest).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(regiontrack_study STATIC batch.cpp journal.cpp statistics.cpp cluster.cpp)
target_link_libraries(regiontrack_study PUBLIC regiontrack_sim regiontrack_output
                                        PRIVATE nlohmann_json::nlohmann_json fmt::fmt OpenSSL::Crypto)
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(MPI COMPONENTS C)
endif()
set(REGIONTRACK_HAVE_MPI "${MPI_C_FOUND}" CACHE INTERNAL "regiontrack batch was built with MPI")
if(MPI_C_FOUND)
  set_source_files_properties(cluster.cpp PROPERTIES COMPILE_DEFINITIONS REGIONTRACK_HAVE_MPI)
  regiontrack_add_module(regiontrack_mpi SOURCES cluster_mpi.cpp LIBS MPI::MPI_C)
  message(STATUS "regiontrack batch: MPI found (MPI ${MPI_C_VERSION})")
else()
  message(STATUS "regiontrack batch: MPI not found, threads only")
endif()
