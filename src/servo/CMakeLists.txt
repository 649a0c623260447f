# seegrasp::servo: the integrator's bench test behind `seegrasp servo`: a detector and the
# controller frame by frame on real images, and the annotated picture of each frame. Drawing with
# OpenCV imgproc only; file and video I/O stay in the CLI.
seegrasp_add_module(servo
  SOURCES servo_session.cpp annotation.cpp
  PUBLIC seegrasp::control seegrasp::vision opencv_core
  PRIVATE opencv_imgproc)
