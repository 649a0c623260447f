# An out-of-tree consumer of the installed package: proves that find_package(seegrasp) works and
# that linking a module pulls in only what its public headers need.
cmake_minimum_required(VERSION 3.25)
project(seegrasp_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(seegrasp CONFIG REQUIRED)
set(SEEGRASP_CONSUMER_MODULES "core" CACHE STRING "seegrasp modules to link")
add_executable(consumer main.cpp)
foreach(m ${SEEGRASP_CONSUMER_MODULES})
  target_link_libraries(consumer PRIVATE seegrasp::${m})
  string(TOUPPER ${m} upper)
  target_compile_definitions(consumer PRIVATE SEEGRASP_CONSUMER_${upper}=1)
endforeach()
