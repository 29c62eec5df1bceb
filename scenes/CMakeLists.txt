# scenes/: the scene loader (YAML -> Scene). yaml_tree.cpp is the only file that includes
# yaml-cpp, so yaml-cpp is a private dependency.
find_package(yaml-cpp REQUIRED)

add_library(regiontrack_scenes STATIC scene_loader.cpp yaml_reader.cpp yaml_tree.cpp
                                      study_loader.cpp study_sampler.cpp obj_mesh.cpp
                                      message_text.cpp)
target_link_libraries(regiontrack_scenes PUBLIC regiontrack_core PRIVATE yaml-cpp)
