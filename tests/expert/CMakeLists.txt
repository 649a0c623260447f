seegrasp_add_test(expert_field_test SOURCES expert_field_test.cpp LIBS seegrasp::expert)
seegrasp_add_test(expert_generator_config_test SOURCES generator_config_test.cpp
  LIBS seegrasp::expert nlohmann_json::nlohmann_json)
seegrasp_add_test(expert_demo_generator_test SOURCES demo_generator_test.cpp
  LIBS seegrasp::expert)
seegrasp_add_test(expert_dataset_generation_test SOURCES dataset_generation_test.cpp
  LIBS seegrasp::expert nlohmann_json::nlohmann_json)
# Runs build/seegrasp: build it first (the tests skip themselves if the CLI is not configured).
seegrasp_add_test(expert_generate_cli_test SOURCES generate_cli_test.cpp
  LIBS seegrasp::expert nlohmann_json::nlohmann_json LABELS slow)
if(TARGET seegrasp)
  add_dependencies(expert_generate_cli_test seegrasp)
endif()
# Sharded generation with threads standing in for MPI ranks: the merge equals the
# one-process file. Runs with or without MPI.
seegrasp_add_test(expert_sharded_generation_test SOURCES sharded_generation_test.cpp
  LIBS seegrasp::expert)
seegrasp_add_test(expert_label_test SOURCES expert_label_test.cpp LIBS seegrasp::expert)
if(TARGET seegrasp)
  add_test(NAME generate_cli_rejects_a_bad_fov_range
           COMMAND seegrasp generate --dataset never.h5 --pairs 10 --fov-range 10,50)
  set_tests_properties(generate_cli_rejects_a_bad_fov_range PROPERTIES
    PASS_REGULAR_EXPRESSION "--fov-range = \"10,50\": expected MIN,MAX in degrees")
endif()
seegrasp_add_test(expert_hand_turn_test SOURCES hand_turn_test.cpp LIBS seegrasp::expert)
seegrasp_add_test(expert_top_clearance_test SOURCES top_clearance_test.cpp LIBS seegrasp::expert)
