seegrasp_add_test(sim_description_test
  SOURCES robot_description_test.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_kinematics_test
  SOURCES kinematics_test.cpp inverse_kinematics_test.cpp velocity_controller_test.cpp
  LIBS seegrasp::sim seegrasp_test_support)
seegrasp_add_test(sim_camera_test
  SOURCES camera_test.cpp sphere_renderer_test.cpp scene_test.cpp
  LIBS seegrasp::sim seegrasp_test_support)
seegrasp_add_test(sim_color_camera_test
  SOURCES color_camera_test.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_object_renderer_test
  SOURCES object_renderer_test.cpp
  LIBS seegrasp::sim)
# Its supersampled reference masks are computed in the test itself: at the sanitizer build's -O0
# the three shapes took 90 s, the longest tests of that run.
if(SEEGRASP_SANITIZE)
  target_compile_options(sim_object_renderer_test PRIVATE -O1)
endif()
seegrasp_add_test(sim_physical_grasp_test
  SOURCES physical_grasp_test.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_world_test
  SOURCES world_test.cpp
  LIBS seegrasp::sim seegrasp_test_support Threads::Threads)

# URDF text over the loader's limits, and the fuzz seed corpus.
seegrasp_add_test(sim_bounded_resources_test
  SOURCES bounded_resources_test.cpp
  LIBS seegrasp::sim seegrasp_test_support)

# libFuzzer target for the URDF loader and the kinematics built from it; needs
# -DSEEGRASP_FUZZ=ON and clang. tools/fuzz.sh urdf runs it on tests/sim/fuzz_corpus.
if(SEEGRASP_FUZZ)
  add_executable(fuzz_urdf fuzz_urdf.cpp)
  target_link_libraries(fuzz_urdf PRIVATE seegrasp::sim)
  target_link_options(fuzz_urdf PRIVATE -fsanitize=fuzzer)
endif()
