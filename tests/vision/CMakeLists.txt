seegrasp_add_test(vision_iconic_test
  SOURCES iconic_test.cpp target_image_test.cpp
  LIBS seegrasp::vision seegrasp_test_support)
seegrasp_add_test(vision_detection_noise_test SOURCES detection_noise_test.cpp LIBS seegrasp::vision)
seegrasp_add_test(vision_color_segmentation_test
  SOURCES color_segmentation_test.cpp hsv_detector_test.cpp
  LIBS seegrasp::vision seegrasp::vision_io)
# Image files from outside: declared sizes, truncation, non-regular paths.
seegrasp_add_test(vision_image_files_test
  SOURCES image_io_test.cpp
  LIBS seegrasp::vision seegrasp::vision_io seegrasp_test_support)
