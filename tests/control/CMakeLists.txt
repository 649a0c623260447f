seegrasp_add_test(control_motion_limiter_test SOURCES motion_limiter_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_controller_test SOURCES controller_test.cpp LIBS seegrasp::control)
