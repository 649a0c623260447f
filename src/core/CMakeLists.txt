seegrasp_add_module(core
  SOURCES atomic_file.cpp child_process.cpp progress.cpp rng.cpp warning.cpp)
