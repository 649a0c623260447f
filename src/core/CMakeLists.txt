seegrasp_add_module(core
  SOURCES atomic_file.cpp crc32c.cpp helper_process.cpp progress.cpp resource_usage.cpp rng.cpp untrusted_text.cpp
  warning.cpp)
