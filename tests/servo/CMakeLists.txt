seegrasp_add_test(servo_session_test SOURCES servo_session_test.cpp
  LIBS seegrasp::servo seegrasp::vision_io)
# Runs build/seegrasp servo: build it first (the tests skip themselves without the CLI).
seegrasp_add_test(servo_cli_test SOURCES servo_cli_test.cpp
  LIBS seegrasp::nn seegrasp::vision_io nlohmann_json::nlohmann_json opencv_videoio)
if(TARGET seegrasp)
  add_dependencies(servo_cli_test seegrasp)
endif()
