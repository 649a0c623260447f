# seegrasp::eval: closed-loop evaluation of the controller on the simulated Panda (docs/
# evaluation.md): episodes through the public control API (1 kHz stage included), the baselines
# (expert, sequential, IBVS) and the paper's metrics, as plain result structs and JSON. Figures
# and videos are drawn from those by seegrasp::report; eval links no image or video codec.
# Public headers name control, sim, expert, nn and vision_dnn types (the perception stage between
# the scene and the observation: perception.hpp); JSON and threads are private.
seegrasp_add_module(eval
  SOURCES
    eval_config.cpp
    eval_plan.cpp
    success_criteria.cpp
    metrics.cpp
    expert_policy.cpp
    sequential_policy.cpp
    disc_features.cpp
    ibvs_policy.cpp
    episode_result.cpp
    observation_source.cpp
    grasp_judge.cpp
    episode_metrics.cpp
    arm_driver.cpp
    clutter.cpp
    episode_runner.cpp
    evaluation.cpp
    perception.cpp
    camera_source.cpp
  PUBLIC seegrasp::control seegrasp::sim seegrasp::expert seegrasp::nn seegrasp::core
         seegrasp::vision_dnn Eigen3::Eigen opencv_core
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
