# physics/: the robots' true dynamics (Bullet, double precision) and the independent separation
# check (FCL). Bullet and FCL are private: the headers expose plain Eigen types only, and exactly
# one source file per component includes them (bullet_world.cpp Bullet; separation_monitor.cpp, with
# its internal fcl_sphere_object.h that the install leaves out, and obstacle_monitor.cpp FCL).
find_package(PkgConfig REQUIRED)
# bullet-float64 is Debian's double-precision Bullet; its Cflags carry -DBT_USE_DOUBLE_PRECISION.
# (BulletConfig-float64.cmake lists relative include and library paths, so pkg-config is used.)
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
find_package(fcl 0.7 REQUIRED CONFIG)

add_library(regiontrack_physics STATIC bullet_world.cpp separation_monitor.cpp obstacle_monitor.cpp)
target_link_libraries(regiontrack_physics
  PUBLIC regiontrack_core Eigen3::Eigen regiontrack_options
  PRIVATE PkgConfig::BULLET64 fcl)
# imported targets' include directories are SYSTEM already; say it for Bullet explicitly, so its
# headers never trip -Wall -Wextra -Wpedantic -Werror
target_include_directories(regiontrack_physics SYSTEM PRIVATE ${BULLET64_INCLUDE_DIRS})
