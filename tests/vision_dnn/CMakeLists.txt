# The ONNX detector against its fixtures (tools/make_onnx_fixture.py exports them from PyTorch).
seegrasp_add_test(vision_dnn_onnx_detector_test SOURCES onnx_detector_test.cpp
  LIBS seegrasp::vision_dnn seegrasp::core)
