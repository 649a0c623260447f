# HDF5 and zlib stay PRIVATE: no HDF5 type appears in a public header, and a program linking
# seegrasp::dataset does not see them. No OpenCV: the contact sheet is drawn by seegrasp::report.
if(NOT HDF5_FOUND OR NOT ZLIB_FOUND)
  message(WARNING "seegrasp: HDF5 or zlib not found (libhdf5-dev, zlib1g-dev): dataset module skipped")
  return()
endif()
# The sources are compiled once, into both the library and its checker program.
add_library(seegrasp_dataset_objects OBJECT
  audit.cpp
  chunk_cache.cpp
  chunk_filters.cpp
  content_digest.cpp
  dataset_checker.cpp
  deflate.cpp
  demo.cpp
  fletcher32.cpp
  hdf5.cpp
  hdf5_attributes.cpp
  isolation.cpp
  layout.cpp
  reader.cpp
  reader_validation.cpp
  sample_index.cpp
  writer.cpp)
target_include_directories(seegrasp_dataset_objects PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(seegrasp_dataset_objects PUBLIC seegrasp::core
                      PRIVATE HDF5::HDF5 ZLIB::ZLIB Threads::Threads ${CMAKE_DL_LIBS})
# Where the installed library finds the installed checker (isolation.cpp).
file(RELATIVE_PATH checker_from_libdir ${CMAKE_INSTALL_FULL_LIBDIR}
     ${CMAKE_INSTALL_FULL_LIBEXECDIR}/seegrasp)
target_compile_definitions(seegrasp_dataset_objects PRIVATE
  SEEGRASP_CHECKER_FROM_LIBDIR="${checker_from_libdir}")

seegrasp_add_module(dataset
  SOURCES $<TARGET_OBJECTS:seegrasp_dataset_objects>
  PUBLIC seegrasp::core
  PRIVATE HDF5::HDF5 ZLIB::ZLIB Threads::Threads ${CMAKE_DL_LIBS})

# seegrasp-dataset-check: the Reader opens an untrusted file in it first (ReaderOptions::isolate,
# docs/security.md). <build>/libexec/seegrasp/ in the build tree, beside <build>/lib/; installed
# under libexec/seegrasp/. Building the library builds it, so every program that links the
# library finds it.
add_executable(seegrasp_dataset_check isolation_main.cpp $<TARGET_OBJECTS:seegrasp_dataset_objects>)
target_link_libraries(seegrasp_dataset_check PRIVATE seegrasp::core HDF5::HDF5 ZLIB::ZLIB
                      Threads::Threads ${CMAKE_DL_LIBS})
target_include_directories(seegrasp_dataset_check PRIVATE ${PROJECT_SOURCE_DIR}/include)
file(RELATIVE_PATH libdir_from_checker ${CMAKE_INSTALL_FULL_LIBEXECDIR}/seegrasp
     ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(seegrasp_dataset_check PROPERTIES
  OUTPUT_NAME seegrasp-dataset-check
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/libexec/seegrasp
  INSTALL_RPATH "$ORIGIN/${libdir_from_checker}")
add_dependencies(seegrasp_dataset seegrasp_dataset_check)
install(TARGETS seegrasp_dataset_check RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/seegrasp)
