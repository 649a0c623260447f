seegrasp_add_test(control_motion_limiter_test SOURCES motion_limiter_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_controller_test SOURCES controller_test.cpp LIBS seegrasp::control)
seegrasp_add_test(control_controller_property_test SOURCES controller_property_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_command_filter_test SOURCES command_filter_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_allocation_test SOURCES allocation_test.cpp LIBS seegrasp::control)
seegrasp_add_test(control_controller_load_test SOURCES controller_load_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_width_streamer_test SOURCES width_streamer_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_async_controller_test SOURCES async_controller_test.cpp
  LIBS seegrasp::control Threads::Threads)
seegrasp_add_test(control_closed_loop_test SOURCES closed_loop_test.cpp LIBS seegrasp::control)
