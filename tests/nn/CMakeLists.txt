seegrasp_add_test(nn_safetensors_test SOURCES safetensors_test.cpp LIBS seegrasp::nn)

# libFuzzer target for the safetensors parser (SEEGRASP_FUZZ is declared at the top
# level, tools/fuzz.sh safetensors runs it). The parser's sources are compiled into the target
# itself, so the target needs only core.
if(SEEGRASP_FUZZ)
  add_executable(fuzz_safetensors fuzz_safetensors.cpp
                 ${PROJECT_SOURCE_DIR}/src/nn/safetensors.cpp
                 ${PROJECT_SOURCE_DIR}/src/nn/safetensors_format.cpp
                 ${PROJECT_SOURCE_DIR}/src/nn/safetensors_header.cpp)
  target_compile_options(fuzz_safetensors PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_safetensors PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_safetensors PRIVATE seegrasp::core nlohmann_json::nlohmann_json)
endif()

# The network: kernels, whole network, model files, inference, optimisers, parity. The kernel
# tests and the naive references (reference.hpp) use the module's internal headers (layers.hpp,
# kernel_table.hpp), through a private include path.
seegrasp_add_test(nn_layers_test SOURCES layers_test.cpp LIBS seegrasp::nn)
# The per-instruction-set kernel copies behind the layers and sessions.
seegrasp_add_test(nn_kernels_test SOURCES kernels_test.cpp LIBS seegrasp::nn)
# The channels-last kernels of the training branch, every copy.
seegrasp_add_test(nn_training_kernels_test SOURCES training_kernels_test.cpp LIBS seegrasp::nn)
# The bfloat16 products of mixed-precision training (skipped on CPUs without AVX-512 BF16).
seegrasp_add_test(nn_bf16_kernels_test SOURCES bf16_kernels_test.cpp LIBS seegrasp::nn)
seegrasp_add_test(nn_network_test SOURCES network_test.cpp LIBS seegrasp::nn)
seegrasp_add_test(nn_model_test SOURCES model_test.cpp LIBS seegrasp::nn)
if(TARGET seegrasp)
  # `seegrasp inspect` on model files.
  add_dependencies(nn_model_test seegrasp)
  target_compile_definitions(nn_model_test PRIVATE SEEGRASP_CLI="$<TARGET_FILE:seegrasp>")
endif()
seegrasp_add_test(nn_inference_test SOURCES inference_test.cpp
  LIBS seegrasp::nn seegrasp_test_support)
foreach(test nn_layers_test nn_kernels_test nn_training_kernels_test nn_bf16_kernels_test nn_network_test nn_inference_test)
  target_include_directories(${test} PRIVATE ${PROJECT_SOURCE_DIR}/src/nn)
endforeach()
seegrasp_add_test(nn_optimizer_test SOURCES optimizer_test.cpp LIBS seegrasp::nn)
seegrasp_add_test(nn_golden_test SOURCES golden_test.cpp
  LIBS seegrasp::nn nlohmann_json::nlohmann_json)
if(TARGET seegrasp)
  # The CLI half runs build/seegrasp predict on the golden PNGs.
  add_dependencies(nn_golden_test seegrasp)
  target_compile_definitions(nn_golden_test PRIVATE SEEGRASP_CLI="$<TARGET_FILE:seegrasp>")
endif()

# Files that claim more memory than they hold, and predict's oversized image headers.
seegrasp_add_test(nn_bounded_resources_test SOURCES bounded_resources_test.cpp
  LIBS seegrasp::nn seegrasp_test_support)
if(TARGET seegrasp)
  add_dependencies(nn_bounded_resources_test seegrasp)
  target_compile_definitions(nn_bounded_resources_test PRIVATE
    SEEGRASP_CLI="$<TARGET_FILE:seegrasp>")
endif()
