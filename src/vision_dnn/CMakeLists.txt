# seegrasp::vision_dnn: a user's YOLO-style ONNX detector through OpenCV's dnn module, behind
# vision's Detector interface. A library of its own so that seegrasp::control (and any program
# that links only the controller) never loads OpenCV's dnn; eval and the servo bench link it.
find_package(OpenCV 4 QUIET COMPONENTS core imgproc dnn)
if(NOT OpenCV_FOUND)
  message(WARNING "seegrasp: OpenCV's dnn module not found (libopencv-dev): vision_dnn skipped")
  return()
endif()
seegrasp_add_module(vision_dnn
  SOURCES onnx_detector.cpp make_detector.cpp
  PUBLIC seegrasp::vision opencv_core
  PRIVATE opencv_imgproc opencv_dnn)
