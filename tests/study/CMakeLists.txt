# Monte-Carlo studies: the study loader and sampler, the batch statistics and journal, and
# `regiontrack batch` end to end (threads, MPI, kill and resume, failures, bad files).
regiontrack_add_test(study_loader_test SOURCES study_loader_test.cpp LIBS regiontrack_scenes)
regiontrack_add_test(study_sampler_test SOURCES study_sampler_test.cpp LIBS regiontrack_scenes)
regiontrack_add_test(statistics_test SOURCES statistics_test.cpp LIBS regiontrack_study)
regiontrack_add_test(journal_test SOURCES journal_test.cpp LIBS regiontrack_study)

find_program(REGIONTRACK_MPIRUN NAMES mpirun mpiexec)
if(NOT REGIONTRACK_MPIRUN OR NOT REGIONTRACK_HAVE_MPI)
  set(REGIONTRACK_MPIRUN "")
endif()
regiontrack_add_test(batch_cli_test SOURCES batch_cli_test.cpp LIBS regiontrack_study)
target_compile_definitions(batch_cli_test PRIVATE REGIONTRACK_BINARY="$<TARGET_FILE:regiontrack>"
                                                  REGIONTRACK_MPIRUN="${REGIONTRACK_MPIRUN}")
add_dependencies(batch_cli_test regiontrack)

# Through `regiontrack batch`: lock, bounds, verified journal, manifest.
regiontrack_add_test(batch_reliability_test SOURCES batch_reliability_test.cpp LIBS regiontrack_study)
target_compile_definitions(batch_reliability_test PRIVATE REGIONTRACK_BINARY="$<TARGET_FILE:regiontrack>")
add_dependencies(batch_reliability_test regiontrack)
# GCC 12 at -O1 with the sanitizers warns falsely inside libstdc++'s std::regex (a moved
# std::function "may be used uninitialized" in regex_automaton.h); the test's own code is clean
target_compile_options(batch_reliability_test PRIVATE -Wno-maybe-uninitialized)
