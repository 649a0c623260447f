if(NOT TARGET seegrasp::dataset)
  return()
endif()

# The internal zlib wrapper, compiled in directly (it is not part of the public API).
seegrasp_add_test(dataset_deflate_test
  SOURCES deflate_test.cpp ${PROJECT_SOURCE_DIR}/src/dataset/deflate.cpp
  LIBS seegrasp::core ZLIB::ZLIB)
target_include_directories(dataset_deflate_test PRIVATE ${PROJECT_SOURCE_DIR}/src/dataset)
# The internal Fletcher-32, against chunks libhdf5's own filter writes.
seegrasp_add_test(dataset_fletcher32_test
  SOURCES fletcher32_test.cpp ${PROJECT_SOURCE_DIR}/src/dataset/fletcher32.cpp
  LIBS seegrasp::core HDF5::HDF5)
target_include_directories(dataset_fletcher32_test PRIVATE ${PROJECT_SOURCE_DIR}/src/dataset)
# "threads": the writer's compression threads, concurrent reads and the checker's threads also
# run under ThreadSanitizer (tools/test.sh --tsan).
seegrasp_add_test(dataset_writer_test
  SOURCES writer_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support Threads::Threads LABELS threads)
seegrasp_add_test(dataset_reader_test
  SOURCES reader_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5 Threads::Threads LABELS threads)
seegrasp_add_test(dataset_layout_test
  SOURCES layout_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5 ZLIB::ZLIB nlohmann_json::nlohmann_json)
# Fletcher-32 on every chunk and checksummed metadata: damaged chunks and attributes refused;
# single-bit flips all over a file refused or harmless (slow under the sanitizers: a fork each).
seegrasp_add_test(dataset_checksum_test
  SOURCES checksum_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5)
seegrasp_add_test(dataset_bitflip_sweep_test
  SOURCES bitflip_sweep_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support LABELS slow)
seegrasp_add_test(dataset_audit_test
  SOURCES audit_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5 LABELS threads)

# Writer throughput (pairs/s, peak RSS) at 224x224x3 and 96x96x1: a measurement, not a test.
add_executable(dataset_writer_bench writer_bench.cpp)
target_link_libraries(dataset_writer_bench PRIVATE seegrasp::dataset Threads::Threads)
set_target_properties(dataset_writer_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# Opening a file with and without the child-process check: a measurement, not a test.
add_executable(dataset_open_bench open_bench.cpp)
target_link_libraries(dataset_open_bench PRIVATE seegrasp::dataset)
set_target_properties(dataset_open_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# libFuzzer target for issue 8; needs clang (-fsanitize=fuzzer).
if(SEEGRASP_FUZZ)
  add_executable(fuzz_dataset fuzz_dataset.cpp)
  target_link_libraries(fuzz_dataset PRIVATE seegrasp::dataset)
  target_compile_options(fuzz_dataset PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_dataset PRIVATE -fsanitize=fuzzer)
endif()

# Files that claim more than they hold, refused before the claim is allocated (issue 8).
seegrasp_add_test(dataset_bounded_resources_test
  SOURCES bounded_resources_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5)
