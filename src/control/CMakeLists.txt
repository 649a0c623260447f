# seegrasp::control: the integrator-facing controller. Its public headers use Eigen, OpenCV core
# (cv::Mat in Observation), nn (the model and its label normalisation) and vision (iconic
# images); nothing else, so a program linking it never sees Bullet, urdfdom or HDF5.
seegrasp_add_module(control
  SOURCES
    async_controller.cpp
    command.cpp
    command_filter.cpp
    controller.cpp
    controller_config.cpp
    motion_limiter.cpp
    network_policy.cpp
    observation.cpp
    width_streamer.cpp
  PUBLIC seegrasp::nn seegrasp::vision Eigen3::Eigen opencv_core
  PRIVATE Threads::Threads)
