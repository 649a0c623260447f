# The exporter's graph read back with the ONNX library's own classes, checker and shape
# inference (libonnx-dev). Numerical parity with OpenCV's dnn module, on both presets, is in
# tests/python/test_onnx_export.py.
if(TARGET onnx)
  seegrasp_add_test(onnx_export_test SOURCES onnx_export_test.cpp
    LIBS seegrasp::onnx_export seegrasp::nn onnx)
endif()
