# seegrasp::expert: the scripted expert (Eq. 2 / Eq. 3 as a label-consistent field), the
# demonstration generator on the simulated Panda, and the dataset driver behind `seegrasp generate`.
# Public headers name sim, vision and dataset types (World, IconicConfig, Demo); Bullet and HDF5
# stay private to those modules. nlohmann_json only writes env_args: private.
seegrasp_add_module(expert
  SOURCES expert_field.cpp expert_label.cpp generator_config.cpp hand_turn.cpp object_sampling.cpp top_clearance.cpp
          demo_generator.cpp
          dataset_generation.cpp sharded_generation.cpp
  PUBLIC seegrasp::core seegrasp::sim seegrasp::vision seegrasp::dataset Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
