# regiontrack_common: the one thread pool (and the study queue on it), the one progress line,
# the one table of exit statuses and the one output writer (atomic, durable, locked,
# self-describing directories; SHA-256 from OpenSSL).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(regiontrack_common STATIC thread_pool.cpp task_queue.cpp progress_line.cpp output_writer.cpp)
target_link_libraries(regiontrack_common PUBLIC regiontrack_core Threads::Threads
                                         PRIVATE OpenSSL::Crypto nlohmann_json::nlohmann_json)
