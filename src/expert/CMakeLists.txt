seegrasp_add_module(expert
  SOURCES expert_field.cpp
  PUBLIC seegrasp::core Eigen3::Eigen)
