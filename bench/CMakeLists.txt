# Google Benchmark programs, one per module that has one (<module>_benchmark).
find_package(benchmark REQUIRED)

if(TARGET seegrasp::control)
  add_executable(control_benchmark control_benchmark.cpp)
  target_link_libraries(control_benchmark PRIVATE seegrasp::control benchmark::benchmark)
endif()
