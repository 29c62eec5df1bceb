# app/: wires scenes, physics and render into the command line.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)

# the built-in copy of scenes/paper2d.yaml (regiontrack run with no scene)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml)
file(READ ${PROJECT_SOURCE_DIR}/scenes/paper2d.yaml PAPER2D_YAML)
configure_file(embedded_scenes.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/embedded_scenes.h @ONLY)

add_library(regiontrack_app STATIC simulation.cpp run_outputs.cpp scene_checks.cpp thread_pool.cpp)
target_link_libraries(regiontrack_app PUBLIC regiontrack_core regiontrack_physics regiontrack_scenes
                                      PRIVATE nlohmann_json::nlohmann_json fmt::fmt)

# `regiontrack batch`: Monte-Carlo studies on threads and, when MPI is found, over MPI ranks.
# batch_mpi.cpp is the only file with MPI calls; MPI starts only under mpirun/srun.
target_sources(regiontrack_app PRIVATE batch.cpp batch_journal.cpp batch_stats.cpp batch_mpi.cpp)
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(MPI COMPONENTS C)
endif()
set(REGIONTRACK_HAVE_MPI "${MPI_C_FOUND}" CACHE INTERNAL "regiontrack batch was built with MPI")
if(MPI_C_FOUND)
  target_link_libraries(regiontrack_app PRIVATE MPI::MPI_C)
  set_source_files_properties(batch_mpi.cpp PROPERTIES COMPILE_DEFINITIONS REGIONTRACK_HAVE_MPI)
  message(STATUS "regiontrack batch: MPI found (MPI ${MPI_C_VERSION})")
else()
  message(STATUS "regiontrack batch: MPI not found, threads only")
endif()
target_include_directories(regiontrack_app PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)

# off-screen frames and video (`regiontrack run --frames/--video`) when render/ is built
if(TARGET regiontrack_render)
  target_sources(regiontrack_app PRIVATE frame_recorder.cpp)
  target_link_libraries(regiontrack_app PUBLIC regiontrack_render)
  target_compile_definitions(regiontrack_app PUBLIC REGIONTRACK_HAVE_RENDER)
endif()

add_executable(regiontrack main.cpp)
target_link_libraries(regiontrack PRIVATE regiontrack_app CLI11::CLI11 fmt::fmt)
