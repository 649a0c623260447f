# HDF5 and zlib stay PRIVATE: no HDF5 type appears in a public header, and a program linking
# seegrasp::dataset does not see them. No OpenCV: the contact sheet is drawn by seegrasp::report.
if(NOT HDF5_FOUND OR NOT ZLIB_FOUND)
  message(WARNING "seegrasp: HDF5 or zlib not found (libhdf5-dev, zlib1g-dev): dataset module skipped")
  return()
endif()
seegrasp_add_module(dataset
  SOURCES
    audit.cpp
    chunk_cache.cpp
    chunk_filters.cpp
    dataset_checker.cpp
    deflate.cpp
    demo.cpp
    fletcher32.cpp
    hdf5.cpp
    hdf5_attributes.cpp
    layout.cpp
    reader.cpp
    reader_validation.cpp
    sample_index.cpp
    writer.cpp
  PUBLIC seegrasp::core
  PRIVATE HDF5::HDF5 ZLIB::ZLIB Threads::Threads)
