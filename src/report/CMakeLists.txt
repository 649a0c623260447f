# seegrasp::report: what people look at, drawn from plain result structs: plots and the paper's
# figures (eval::Evaluation), the episode video (an eval::TickObserver), the dataset contact
# sheet (dataset::Reader) and the demo's markdown report. The only module that links OpenCV's
# imgcodecs (through vision_io) and videoio (OpenCV's FFmpeg backend writes the MP4s), so that
# eval and dataset stay free of file-format and video code.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio)
seegrasp_add_module(report
  SOURCES
    plot.cpp
    figures.cpp
    episode_video.cpp
    camera_frames.cpp
    contact_sheet.cpp
    demo_report.cpp
    round_figure.cpp
  PUBLIC seegrasp::eval seegrasp::dataset seegrasp::core Eigen3::Eigen opencv_core
  PRIVATE seegrasp::vision_io opencv_imgproc opencv_videoio)
