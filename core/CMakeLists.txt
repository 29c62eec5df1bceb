# core/: the paper's controller and its math. Links Eigen only.
add_library(regiontrack_core STATIC
  controller.cpp disturbance.cpp neighbors.cpp potentials.cpp region.cpp region_metrics.cpp
  obstacle.cpp obstacle_field.cpp obstacle_mesh_check.cpp region_motion.cpp triangle_mesh.cpp
  time_function.cpp environment.cpp)
target_link_libraries(regiontrack_core PUBLIC Eigen3::Eigen regiontrack_options)
