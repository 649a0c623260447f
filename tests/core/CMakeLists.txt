# The program helper_process_test starts, beside the test programs.
add_executable(core_test_helper helper_program.cpp)
target_link_libraries(core_test_helper PRIVATE seegrasp::core)
set_target_properties(core_test_helper PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

seegrasp_add_test(core_test
  SOURCES rng_test.cpp atomic_file_test.cpp warning_test.cpp helper_process_test.cpp
    untrusted_text_test.cpp crc32c_test.cpp
  LIBS seegrasp::core LABELS threads)
add_dependencies(core_test core_test_helper)
