# The command line against damaged files: error exits, never signals.
if(TARGET seegrasp AND TARGET seegrasp::dataset AND TARGET seegrasp::nn)
  seegrasp_add_test(cli_corrupt_files_test SOURCES corrupt_files_test.cpp
    LIBS seegrasp::dataset seegrasp::nn seegrasp_test_support HDF5::HDF5 TIMEOUT 900)
  add_dependencies(cli_corrupt_files_test seegrasp)
  target_compile_definitions(cli_corrupt_files_test PRIVATE SEEGRASP_CLI="$<TARGET_FILE:seegrasp>")
endif()
# Hostile inputs (tools/make_hostile_inputs.py) through every subcommand that reads them.
if(TARGET seegrasp AND TARGET seegrasp::dataset AND TARGET seegrasp::nn)
  seegrasp_add_test(cli_hostile_inputs_test SOURCES hostile_inputs_test.cpp
    LIBS seegrasp::dataset seegrasp::nn seegrasp_test_support nlohmann_json::nlohmann_json
    LABELS slow TIMEOUT 900)
  add_dependencies(cli_hostile_inputs_test seegrasp)
  target_compile_definitions(cli_hostile_inputs_test PRIVATE SEEGRASP_CLI="$<TARGET_FILE:seegrasp>")
endif()
# Every subcommand's --help against its table in docs/cli.md.
if(TARGET seegrasp)
  find_program(SEEGRASP_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(SEEGRASP_PYTHON3)
    add_test(NAME cli_help_matches_docs
             COMMAND ${SEEGRASP_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/check_cli_docs.py
                     $<TARGET_FILE:seegrasp> ${PROJECT_SOURCE_DIR}/docs/cli.md)
  endif()
endif()
