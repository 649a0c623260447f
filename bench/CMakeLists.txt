# Google Benchmark programs, one per module that has one (<module>_benchmark).
find_package(benchmark REQUIRED)

if(TARGET seegrasp::control)
  add_executable(control_benchmark control_benchmark.cpp)
  target_link_libraries(control_benchmark PRIVATE seegrasp::control benchmark::benchmark)
endif()

if(TARGET seegrasp::nn)
  add_executable(nn_benchmark nn_benchmark.cpp)
  target_link_libraries(nn_benchmark PRIVATE seegrasp::nn benchmark::benchmark)
endif()

if(TARGET seegrasp::sim)
  add_executable(sim_benchmark sim_benchmark.cpp)
  target_link_libraries(sim_benchmark PRIVATE seegrasp::sim benchmark::benchmark)
endif()

if(TARGET seegrasp::expert)
  add_executable(expert_benchmark expert_benchmark.cpp)
  target_link_libraries(expert_benchmark PRIVATE seegrasp::expert benchmark::benchmark)
endif()
