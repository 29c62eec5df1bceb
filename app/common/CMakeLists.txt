# regiontrack_common: the one thread pool (and the study queue on it), the one progress line,
# the one table of exit statuses.
add_library(regiontrack_common STATIC thread_pool.cpp task_queue.cpp progress_line.cpp)
target_link_libraries(regiontrack_common PUBLIC regiontrack_core Threads::Threads)
