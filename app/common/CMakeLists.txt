# regiontrack_common: the one thread pool (and the study queue on it), the one progress line,
# the one table of exit statuses and the one output writer (atomic, durable, locked,
# self-describing directories; SHA-256 from OpenSSL).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(regiontrack_common STATIC thread_pool.cpp task_queue.cpp progress_line.cpp output_writer.cpp
                                      signal_cleanup.cpp
                                      module_loader.cpp)
target_link_libraries(regiontrack_common PUBLIC regiontrack_core Threads::Threads
                                         PRIVATE OpenSSL::Crypto nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# the modules loaded on use (module_loader.h): next to the executable, or bin/<this>/ installed
set_source_files_properties(module_loader.cpp PROPERTIES COMPILE_DEFINITIONS
                            REGIONTRACK_MODULE_DIR_FROM_BIN="${REGIONTRACK_MODULE_DIR_FROM_BIN}")
