seegrasp_add_test(sim_description_test
  SOURCES robot_description_test.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_kinematics_test
  SOURCES kinematics_test.cpp inverse_kinematics_test.cpp velocity_controller_test.cpp
          ../vision/alloc_counter.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_camera_test
  SOURCES camera_test.cpp sphere_renderer_test.cpp scene_test.cpp ../vision/alloc_counter.cpp
  LIBS seegrasp::sim)
seegrasp_add_test(sim_world_test
  SOURCES world_test.cpp ../vision/alloc_counter.cpp
  LIBS seegrasp::sim Threads::Threads)
