seegrasp_add_module(core
  SOURCES atomic_file.cpp progress.cpp rng.cpp warning.cpp)
