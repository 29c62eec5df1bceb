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

# The fast path (BulletWorld: Bullet's per-body loops and its contact-free solver step, shortened
# for robots that do not rotate) was derived from Bullet 3.24's source and is verified bit for bit
# against it (BulletWorldTest.ShortcutsAreBitIdenticalToBullet, GoldenOutputs.ShippedScenes). It is
# compiled in only when the Bullet found here is that version, read off its own header; any other
# version steps as plain Bullet.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_INCLUDES ${BULLET64_INCLUDE_DIRS})
set(CMAKE_REQUIRED_DEFINITIONS ${BULLET64_CFLAGS_OTHER})
set(CMAKE_REQUIRED_QUIET ON)
check_cxx_source_compiles("
#include <LinearMath/btScalar.h>
#if BT_BULLET_VERSION != 324
#error another Bullet
#endif
int main() { return 0; }" REGIONTRACK_BULLET_IS_324)
unset(CMAKE_REQUIRED_INCLUDES)
unset(CMAKE_REQUIRED_DEFINITIONS)
unset(CMAKE_REQUIRED_QUIET)
if(REGIONTRACK_BULLET_IS_324)
  target_compile_definitions(regiontrack_physics PRIVATE REGIONTRACK_BULLET_FAST_PATH=1)
else()
  message(STATUS "regiontrack: Bullet ${BULLET64_VERSION} is not 3.24, for which the fast path "
                 "was verified: every step is plain Bullet")
endif()
