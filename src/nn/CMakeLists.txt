# The vector kernels exist once per instruction set (src/nn/isa/): each copy is its own file
# compiled with its own -m flags, and kernels.cpp picks one at run time from CPUID. So a portable
# build (the default) runs on any x86-64 and still uses AVX-512 where the CPU has it.
set(SEEGRASP_NN_KERNELS isa/kernels_baseline.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND SEEGRASP_NN_KERNELS isa/kernels_avx2.cpp isa/kernels_avx512.cpp
       isa/kernels_avx512_bf16.cpp isa/conv_avx512_bf16.cpp)
  # -Wno-(maybe-)uninitialized: GCC 12 false positives inside its own AVX-512 intrinsics
  # (_mm512_undefined_ps and friends).
  set_source_files_properties(isa/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(isa/kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx2;-mfma;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-Wno-maybe-uninitialized;-Wno-uninitialized")
  # The bf16 products: AVX-512 BF16 on top (vdpbf16ps, vcvtne2ps2bf16); used only where CPUID
  # reports it (kernels_avx512.cpp).
  set_source_files_properties(isa/kernels_avx512_bf16.cpp isa/conv_avx512_bf16.cpp
    PROPERTIES COMPILE_OPTIONS
    "-mavx2;-mfma;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bf16;-Wno-maybe-uninitialized;-Wno-uninitialized")
endif()
if(SEEGRASP_NATIVE)
  set_source_files_properties(kernels.cpp PROPERTIES COMPILE_DEFINITIONS SEEGRASP_NATIVE_BUILD)
endif()

seegrasp_add_module(nn
  SOURCES safetensors.cpp safetensors_format.cpp safetensors_header.cpp
          architecture.cpp tensor.cpp image.cpp label_normalization.cpp parameters.cpp model.cpp
          model_setup.cpp
          kernels.cpp peak.cpp ${SEEGRASP_NN_KERNELS} winograd.cpp profiler.cpp
          gemm.cpp dense.cpp branch.cpp branch_plan.cpp training_branch.cpp
          inference_session.cpp training_session.cpp training_precision.cpp optimizer.cpp
  PUBLIC seegrasp::core
  PRIVATE nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
# GCC 12 false positive: -Wrestrict inside std::string concatenation (GCC bug 105329).
set_source_files_properties(image.cpp label_normalization.cpp model_setup.cpp PROPERTIES COMPILE_OPTIONS -Wno-restrict)
