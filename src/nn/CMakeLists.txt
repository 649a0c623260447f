seegrasp_add_module(nn
  SOURCES safetensors.cpp
  PUBLIC seegrasp::core
  PRIVATE nlohmann_json::nlohmann_json)
