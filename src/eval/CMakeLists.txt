# seegrasp::eval: closed-loop evaluation of the controller on the simulated Panda (docs/
# evaluation.md): episodes through the public control API (1 kHz stage included), the baselines
# (expert, sequential, IBVS), the paper's metrics, figures (drawn with OpenCV) and videos.
# Public headers name control, sim, expert and nn types; JSON, video I/O and threads are private.
# videoio (OpenCV's FFmpeg backend, Debian's libopencv-dev) writes the MP4s.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
seegrasp_add_module(eval
  SOURCES
    eval_config.cpp
    success_criteria.cpp
    metrics.cpp
    expert_policy.cpp
    sequential_policy.cpp
    ibvs_policy.cpp
    episode_runner.cpp
    evaluation.cpp
    plot.cpp
    figures.cpp
    episode_video.cpp
  PUBLIC seegrasp::control seegrasp::sim seegrasp::expert seegrasp::nn seegrasp::core
         Eigen3::Eigen opencv_core
  PRIVATE seegrasp::vision_io nlohmann_json::nlohmann_json Threads::Threads opencv_imgproc opencv_imgcodecs
          opencv_videoio)
