# seegrasp::onnx_export: the network as an ONNX file, written with the ONNX project's protobuf
# classes (Debian's libonnx-dev, libprotobuf-dev). Both stay PRIVATE: the public header names only
# nn's types, and a program that links seegrasp::control never loads protobuf.
# (cmake/Dependencies.cmake looks for both.)
if(NOT Protobuf_FOUND OR NOT ONNX_FOUND)
  message(WARNING "seegrasp: libonnx-dev or libprotobuf-dev not found: onnx_export (and "
                  "`seegrasp export`) skipped")
  return()
endif()
seegrasp_add_module(onnx_export
  SOURCES onnx_export.cpp
  PUBLIC seegrasp::nn
  PRIVATE onnx_proto protobuf::libprotobuf)
