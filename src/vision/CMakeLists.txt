# seegrasp::vision: iconic images, detections, colour segmentation. OpenCV core/imgproc are public
# (cv::Mat in headers); imgcodecs only serves image_io.cpp.
seegrasp_add_module(vision
  SOURCES circle.cpp iconic.cpp target_image.cpp color_segmentation.cpp image_io.cpp
  PUBLIC seegrasp::core opencv_core opencv_imgproc
  PRIVATE opencv_imgcodecs)
