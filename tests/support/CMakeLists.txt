# Helpers shared by the test suite: the one allocation tracker (allocation_tracker.hpp: counts
# the process's allocations and live heap bytes) and header-only fixtures (synthetic_dataset.hpp:
# small datasets; hdf5_edit.hpp: damaging a dataset file through the HDF5 C API).
# A test links seegrasp_test_support and includes them by name.
add_library(seegrasp_test_support STATIC allocation_tracker.cpp)
target_include_directories(seegrasp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seegrasp_test_support PUBLIC seegrasp::core)
