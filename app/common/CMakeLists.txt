# regiontrack_common: the one thread pool and the one table of exit statuses.
add_library(regiontrack_common STATIC thread_pool.cpp)
target_link_libraries(regiontrack_common PUBLIC regiontrack_core Threads::Threads)
