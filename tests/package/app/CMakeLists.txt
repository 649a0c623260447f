# An out-of-tree consumer of the installed package: proves that find_package(seegrasp) works, that
# linking a module pulls in only what its public headers need, and that the controller's headers
# compile as C++17 (ROS 2 Humble's and libfranka's standard; docs/integration.md).
cmake_minimum_required(VERSION 3.25)
project(seegrasp_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
find_package(seegrasp CONFIG REQUIRED)
set(SEEGRASP_CONSUMER_MODULES "core" CACHE STRING "seegrasp modules to link")
add_executable(consumer main.cpp)
# -pedantic-errors: a C++20 construct in a header is an error here, not a GNU extension.
target_compile_options(consumer PRIVATE -Wall -Wextra -pedantic-errors)
foreach(m ${SEEGRASP_CONSUMER_MODULES})
  target_link_libraries(consumer PRIVATE seegrasp::${m})
  string(TOUPPER ${m} upper)
  target_compile_definitions(consumer PRIVATE SEEGRASP_CONSUMER_${upper}=1)
endforeach()
# The network module's own headers need C++20 (std::span); a consumer that uses them says so.
if("nn" IN_LIST SEEGRASP_CONSUMER_MODULES)
  add_executable(consumer_nn nn_main.cpp)
  set_target_properties(consumer_nn PROPERTIES CXX_STANDARD 20)
  target_link_libraries(consumer_nn PRIVATE seegrasp::nn)
endif()

# Two programs written against docs/api.md only: C++20 (a model made, saved and run; a dataset
# written and read through the installed checker) and C++17 (the control loop on that model).
option(SEEGRASP_CONSUMER_API "build the docs/api.md programs (control and dataset)" OFF)
if(SEEGRASP_CONSUMER_API)
  add_executable(api_cpp20 api_cpp20.cpp)
  set_target_properties(api_cpp20 PROPERTIES CXX_STANDARD 20)
  target_compile_options(api_cpp20 PRIVATE -Wall -Wextra -pedantic-errors)
  target_link_libraries(api_cpp20 PRIVATE seegrasp::nn seegrasp::dataset)
  add_executable(api_cpp17 api_cpp17.cpp)
  target_compile_options(api_cpp17 PRIVATE -Wall -Wextra -pedantic-errors)
  find_package(Threads REQUIRED)
  target_link_libraries(api_cpp17 PRIVATE seegrasp::control Threads::Threads)
endif()
