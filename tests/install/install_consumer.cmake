# cmake -DBUILD_DIR=... -DCONSUMER_SOURCE=... -DWORK_DIR=... -P install_consumer.cmake
# 1. cmake --install BUILD_DIR --prefix WORK_DIR/prefix
# 2. configure + build CONSUMER_SOURCE against that prefix only (CMAKE_PREFIX_PATH), in a
#    directory outside the source and build trees
# 3. run the consumer: it links regiontrack::core, ::scenes and ::sim and runs a shipped scene
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${what}:\n${out}${err}")
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "${what} failed (${status})")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
run_step("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(file bin/regiontrack include/core/controller.h include/app/sim/simulation.h
             share/regiontrack/scenes/paper2d.yaml lib/cmake/regiontrack/regiontrackConfig.cmake)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()
run_step("configure the consumer" ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE} -B ${WORK_DIR}/consumer
         -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release
         -DREGIONTRACK_SOURCE_DIR=${SOURCE_DIR} -DREGIONTRACK_BUILD_DIR=${BUILD_DIR}
         -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
         "-DCMAKE_EXE_LINKER_FLAGS=${SANITIZER_LINK_FLAGS}")
run_step("build the consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer -j2)
run_step("run the consumer" ${WORK_DIR}/consumer/consumer)
if(NOT last_output MATCHES "consumer: ok")
  message(FATAL_ERROR "the consumer did not report ok")
endif()
run_step("run the installed binary" ${prefix}/bin/regiontrack validate
         ${prefix}/share/regiontrack/scenes/smoke.yaml)
# every shipped scene validates from the installed copy: each file it reads (a mesh) is installed
file(GLOB shipped_scenes ${SOURCE_DIR}/scenes/*.yaml)
foreach(scene ${shipped_scenes})
  get_filename_component(name ${scene} NAME)
  run_step("the installed ${name} validates" ${prefix}/bin/regiontrack validate
           ${prefix}/share/regiontrack/scenes/${name})
endforeach()
run_step("the installed gate3d runs" ${prefix}/bin/regiontrack run
         ${prefix}/share/regiontrack/scenes/gate3d.yaml --quiet --duration 0.2
         --out ${WORK_DIR}/gate3d_run)
# no empty directories under include/ (the header install copies *.h only)
file(GLOB_RECURSE installed_dirs LIST_DIRECTORIES true ${prefix}/include/*)
foreach(d ${installed_dirs})
  if(IS_DIRECTORY ${d})
    file(GLOB entries ${d}/*)
    if(NOT entries)
      message(FATAL_ERROR "installed an empty directory: ${d}")
    endif()
  endif()
endforeach()
# 3b. the modules the installed binary loads on use, found from bin/ in the prefix: a run that
#     renders loads regiontrack_osmesa.so from MODULE_DIR
foreach(module osmesa mpi)
  string(TOUPPER ${module} upper)
  if(HAVE_${upper} AND NOT EXISTS ${prefix}/${MODULE_DIR}/regiontrack_${module}.so)
    message(FATAL_ERROR "not installed: ${MODULE_DIR}/regiontrack_${module}.so")
  endif()
endforeach()
if(HAVE_RENDER)
  run_step("the installed binary renders" ${CMAKE_COMMAND} -E env --unset=REGIONTRACK_MODULE_DIR
           ${prefix}/bin/regiontrack run ${prefix}/share/regiontrack/scenes/smoke.yaml --quiet
           --duration 0.2 --fps 10 --size 64x48 --frames ${WORK_DIR}/frames
           --out ${WORK_DIR}/frames_run)
  if(NOT EXISTS ${WORK_DIR}/frames/frame_000001.png)
    message(FATAL_ERROR "the installed binary wrote no frames")
  endif()
endif()
# 4. the installed Python module (PYTHONPATH=P/lib/python3/dist-packages), when built (its code
#    has no ';': run_step's arguments are a CMake list)
if(PYTHON_EXECUTABLE)
  set(sanitizer_env "")
  if(SANITIZER_PRELOAD)  # an ASan build (see tests/python/CMakeLists.txt)
    set(sanitizer_env LD_PRELOAD=${SANITIZER_PRELOAD} "ASAN_OPTIONS=$ENV{ASAN_OPTIONS}:detect_leaks=0")
  endif()
  run_step("the installed Python module"
           ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/lib/python3/dist-packages ${sanitizer_env}
           ${PYTHON_EXECUTABLE} -c
           "import os, regiontrack as rt
d = rt.shipped_scenes_dir()
assert d.startswith(os.path.normpath('${prefix}')), d
assert rt.__file__.startswith('${prefix}'), rt.__file__
s = rt.run(rt.load_scene(os.path.join(d, 'smoke.yaml'), ['duration=0.2']))
assert s['completed'], s
print('python: ok')")
  if(NOT last_output MATCHES "python: ok")
    message(FATAL_ERROR "the installed Python module did not report ok")
  endif()
endif()
file(REMOVE_RECURSE ${WORK_DIR})
