# app/: wires scenes, physics and render into a closed loop, its outputs, studies and the command line.
# One folder per part, each one CMake target; dependencies point one way:
#   cli -> {study, output} -> sim -> common, and sim -> {core, physics, scenes}.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)

add_subdirectory(common)  # regiontrack_common: the mechanisms every command shares
add_subdirectory(sim)     # regiontrack_sim: the closed loop (simulation, run, checks)
add_subdirectory(output)  # regiontrack_output: a run directory, frames and video
add_subdirectory(study)   # regiontrack_study: Monte-Carlo studies (threads, MPI, journal)
add_subdirectory(cli)     # regiontrack: the command line, a thin wiring layer
add_subdirectory(python)  # the Python module `regiontrack` (pybind11; skipped without it)
