seegrasp_add_test(sim_description_test
  SOURCES robot_description_test.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_kinematics_test
  SOURCES kinematics_test.cpp inverse_kinematics_test.cpp velocity_controller_test.cpp
  LIBS seegrasp::sim seegrasp_test_support)
seegrasp_add_test(sim_camera_test
  SOURCES camera_test.cpp sphere_renderer_test.cpp scene_test.cpp grasp_axis_test.cpp
  LIBS seegrasp::sim seegrasp_test_support)
seegrasp_add_test(sim_color_camera_test
  SOURCES color_camera_test.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_hand_view_test
  SOURCES hand_view_test.cpp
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

# seegrasp render: the ball in front of the home pose is seen and detected, and a joint outside
# its limits is refused naming the joint.
if(TARGET seegrasp)
  add_test(NAME render_cli_sees_the_ball
           COMMAND seegrasp render --q 0,-0.3,0,-2.2,0,1.9,0.785 --ball 0.5,0,0.04 --color
                   --out ${CMAKE_CURRENT_BINARY_DIR}/render_cli)
  set_tests_properties(render_cli_sees_the_ball PROPERTIES
    PASS_REGULAR_EXPRESSION "\"status\": \"detected\".*\"fully_in_view\": true")
  add_test(NAME render_cli_refuses_a_joint_outside_its_limits
           COMMAND seegrasp render --q 0,-0.3,0,-2.2,0,5,0.785 --ball 0.5,0,0.04
                   --out ${CMAKE_CURRENT_BINARY_DIR}/render_cli_refused)
  set_tests_properties(render_cli_refuses_a_joint_outside_its_limits PROPERTIES
    PASS_REGULAR_EXPRESSION "--q\\[5\\] = 5 rad is outside the limits of joint 'panda_joint6'")
endif()
