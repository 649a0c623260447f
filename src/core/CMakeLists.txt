seegrasp_add_module(core
  SOURCES atomic_file.cpp child_process.cpp progress.cpp resource_usage.cpp rng.cpp warning.cpp)
