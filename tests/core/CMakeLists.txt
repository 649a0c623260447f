seegrasp_add_test(core_test
  SOURCES rng_test.cpp atomic_file_test.cpp warning_test.cpp child_process_test.cpp
  LIBS seegrasp::core LABELS threads)
