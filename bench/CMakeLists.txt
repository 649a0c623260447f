# One place for the benchmarks (docs/development.md): the workloads and measuring helpers in
# seegrasp_bench, used both by the Google Benchmark programs below (one per module,
# <module>_benchmark, only with SEEGRASP_BUILD_BENCH) and by `seegrasp bench` (src/cli/bench.cpp),
# whose report sections live here too (sections/). A figure from either comes from the same code.
add_library(seegrasp_bench STATIC measure.cpp sections/sections.cpp)
target_include_directories(seegrasp_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seegrasp_bench PUBLIC seegrasp::core nlohmann_json::nlohmann_json)
# <module>:<sources> as in src/cli/CMakeLists.txt; a module's part is built when it exists.
foreach(entry
    "nn:sections/presets.cpp,sections/training.cpp"
    "sim:sim_workloads.cpp,sections/sim.cpp"
    "expert:sections/generate.cpp"
    "control:control_workloads.cpp,sections/control.cpp"
    # the model and its dataset: nn and dataset, which train has both of
    "train:sections/precision.cpp")
  string(REPLACE ":" ";" parts "${entry}")
  string(REPLACE "," ";" parts "${parts}")
  list(GET parts 0 module)
  list(REMOVE_AT parts 0)
  if(TARGET seegrasp::${module})
    target_sources(seegrasp_bench PRIVATE ${parts})
    target_link_libraries(seegrasp_bench PUBLIC seegrasp::${module})
    string(TOUPPER ${module} upper)
    target_compile_definitions(seegrasp_bench PRIVATE SEEGRASP_HAVE_${upper}=1)
  endif()
endforeach()

if(NOT SEEGRASP_BUILD_BENCH)
  return()
endif()
find_package(benchmark REQUIRED)
foreach(module control nn sim expert)
  if(TARGET seegrasp::${module})
    add_executable(${module}_benchmark ${module}_benchmark.cpp)
    target_link_libraries(${module}_benchmark PRIVATE seegrasp_bench benchmark::benchmark)
  endif()
endforeach()
# The kernel benchmarks time the nn module's internal kernels (src/nn/layers.hpp).
if(TARGET nn_benchmark)
  target_include_directories(nn_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/src/nn)
endif()
# The dataset writer's throughput and peak memory (its own main: options for image size,
# producers, compression): build/dataset_writer_benchmark --help.
if(TARGET seegrasp::dataset)
  add_executable(dataset_writer_benchmark dataset_writer_benchmark.cpp)
  target_link_libraries(dataset_writer_benchmark PRIVATE seegrasp_bench seegrasp::dataset
                        Threads::Threads)
  # Opening a file with and without the child-process check, and a full checked read.
  add_executable(dataset_open_benchmark dataset_open_benchmark.cpp)
  target_link_libraries(dataset_open_benchmark PRIVATE seegrasp::dataset)
endif()
