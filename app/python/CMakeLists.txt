# The Python module `regiontrack`: app/python/regiontrack/ (the Python side) and _regiontrack
# (module.cpp, pybind11), assembled in ${CMAKE_BINARY_DIR}/python/regiontrack/ so that the build
# tree's python/ directory is importable (tools/setup.sh points the interpreters' site-packages
# at it with a .pth file). Debian's pybind11 is built for /usr/bin/python3: that interpreter is
# the default.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT pybind11_FOUND)
  message(STATUS "regiontrack Python module: not built (needs pybind11-dev and python3-dev)")
  set(REGIONTRACK_HAVE_PYTHON OFF CACHE INTERNAL "the Python module is built")
  return()
endif()
message(STATUS "regiontrack Python module: for ${Python_EXECUTABLE} (Python ${Python_VERSION})")
set(REGIONTRACK_HAVE_PYTHON ON CACHE INTERNAL "the Python module is built")
set(REGIONTRACK_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "the module's interpreter")

# the static libraries go into a shared object: position-independent code
foreach(lib regiontrack_core regiontrack_physics regiontrack_scenes regiontrack_common
            regiontrack_sim regiontrack_output regiontrack_study regiontrack_render_frames
            regiontrack_render)
  if(TARGET ${lib})
    set_property(TARGET ${lib} PROPERTY POSITION_INDEPENDENT_CODE ON)
  endif()
endforeach()

set(REGIONTRACK_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "importable build directory")
# NO_EXTRAS: no LTO (the libraries are not LTO objects; a plain link is much faster)
pybind11_add_module(_regiontrack NO_EXTRAS module.cpp)
if(TARGET regiontrack_render)
  target_sources(_regiontrack PRIVATE frame_snapshot.cpp)
  # the module links the rasteriser itself (the command line loads it on use)
  target_link_libraries(_regiontrack PRIVATE regiontrack_render fmt::fmt)
endif()
target_link_libraries(_regiontrack PRIVATE regiontrack_study regiontrack_output regiontrack_options)
# the module's scene search falls back to the source tree's scenes/
target_compile_definitions(_regiontrack PRIVATE REGIONTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(_regiontrack PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                              ${REGIONTRACK_PYTHON_DIR}/regiontrack)
# the package's Python files, copied next to the extension at build time
file(GLOB REGIONTRACK_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regiontrack/*.py)
set(copied)
foreach(src ${REGIONTRACK_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${REGIONTRACK_PYTHON_DIR}/regiontrack/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src}
                             ${REGIONTRACK_PYTHON_DIR}/regiontrack/${name}
                     DEPENDS ${src})
  list(APPEND copied ${REGIONTRACK_PYTHON_DIR}/regiontrack/${name})
endforeach()
add_custom_target(regiontrack_python ALL DEPENDS ${copied} _regiontrack)

# cmake --install: P/lib/python3/dist-packages/regiontrack (PYTHONPATH=P/lib/python3/dist-packages)
install(TARGETS _regiontrack LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/regiontrack)
install(FILES ${REGIONTRACK_PY_SOURCES}
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/regiontrack)
