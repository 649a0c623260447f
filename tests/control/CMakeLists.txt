seegrasp_add_test(control_motion_limiter_test SOURCES motion_limiter_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_controller_test SOURCES controller_test.cpp LIBS seegrasp::control)
seegrasp_add_test(control_controller_property_test SOURCES controller_property_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_command_filter_test SOURCES command_filter_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_allocation_test SOURCES allocation_test.cpp
  LIBS seegrasp::control seegrasp_test_support)
seegrasp_add_test(control_controller_load_test SOURCES controller_load_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_width_streamer_test SOURCES width_streamer_test.cpp
  LIBS seegrasp::control)
seegrasp_add_test(control_async_controller_test SOURCES async_controller_test.cpp
  LIBS seegrasp::control Threads::Threads LABELS threads)
# A million 1 kHz steps against a camera thread and a network of varying latency (simulated
# time, real threads).
seegrasp_add_test(control_soak_test SOURCES soak_test.cpp
  LIBS seegrasp::control Threads::Threads LABELS threads)
seegrasp_add_test(control_closed_loop_test SOURCES closed_loop_test.cpp LIBS seegrasp::control)

# libFuzzer target for the observation -> command path; needs -DSEEGRASP_FUZZ=ON and
# clang. tools/fuzz.sh controller runs it on tests/control/fuzz_corpus.
if(SEEGRASP_FUZZ)
  add_executable(fuzz_controller fuzz_controller.cpp)
  target_link_libraries(fuzz_controller PRIVATE seegrasp::control)
  target_link_options(fuzz_controller PRIVATE -fsanitize=fuzzer)
endif()
# Huge cv::Mat headers and source sizes on the observation path.
seegrasp_add_test(control_bounded_resources_test
  SOURCES bounded_resources_test.cpp LIBS seegrasp::control seegrasp_test_support)
