foreach(t time_function region_motion region potentials neighbors controller disturbance obstacle
          obstacle_field obstacle_mesh_check triangle_mesh environment)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}_test.cpp)
    regiontrack_add_test(${t}_test SOURCES ${t}_test.cpp LIBS regiontrack_core)
  endif()
endforeach()
