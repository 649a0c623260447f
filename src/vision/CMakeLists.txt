# seegrasp::vision: iconic images, detections, colour segmentation. OpenCV core/imgproc are public
# (cv::Mat in headers).
seegrasp_add_module(vision
  SOURCES circle.cpp iconic.cpp target_image.cpp color_segmentation.cpp detection_noise.cpp
          detector.cpp detector_spec.cpp hsv_detector.cpp
  PUBLIC seegrasp::core opencv_core opencv_imgproc)

# seegrasp::vision_io: image files (PNG out, any format in). Kept apart from vision because
# Debian's imgcodecs loads GDAL and, through it, HDF5: a program that links only the controller
# (control -> vision) must not carry them.
seegrasp_add_module(vision_io
  SOURCES image_io.cpp mp4_writer.cpp
  PUBLIC seegrasp::vision
  PRIVATE opencv_imgcodecs opencv_videoio)
