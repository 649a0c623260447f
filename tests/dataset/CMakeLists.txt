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

# libFuzzer target; needs clang (-fsanitize=fuzzer).
if(SEEGRASP_FUZZ)
  add_executable(fuzz_dataset fuzz_dataset.cpp)
  target_link_libraries(fuzz_dataset PRIVATE seegrasp::dataset)
  target_compile_options(fuzz_dataset PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_dataset PRIVATE -fsanitize=fuzzer)
endif()

# Files that claim more than they hold, refused before the claim is allocated.
seegrasp_add_test(dataset_bounded_resources_test
  SOURCES bounded_resources_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5)
# The containment started from many threads at once (under ASan and TSan too: threads).
seegrasp_add_test(dataset_isolation_stress_test
  SOURCES isolation_stress_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support Threads::Threads LABELS threads)
# Links, virtual datasets, external storage, bad states, deep JSON, non-regular paths.
seegrasp_add_test(dataset_hostile_structure_test
  SOURCES hostile_structure_test.cpp
  LIBS seegrasp::dataset seegrasp_test_support HDF5::HDF5)
