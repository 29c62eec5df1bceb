# regiontrack_sim: the closed loop. Bullet bodies with the true parameters, the controller applied
# as external forces, the FCL monitors, per-step metrics, the run's summary and verdict figures.
add_library(regiontrack_sim STATIC simulation.cpp run_tally.cpp scene_checks.cpp)
target_link_libraries(regiontrack_sim PUBLIC regiontrack_core regiontrack_physics regiontrack_scenes
                                             regiontrack_common PRIVATE fmt::fmt)
