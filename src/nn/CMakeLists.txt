seegrasp_add_module(nn
  SOURCES safetensors.cpp
          architecture.cpp tensor.cpp image.cpp label_normalization.cpp parameters.cpp model.cpp
          model_setup.cpp
          gemm.cpp conv.cpp pool.cpp dense.cpp branch.cpp
          inference_session.cpp training_session.cpp optimizer.cpp
  PUBLIC seegrasp::core
  # Eigen stays private: the public headers use plain spans, so consumers need neither Eigen nor
  # its alignment flags to match ours.
  PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen OpenMP::OpenMP_CXX)
# GCC 12 false positives at -O3 -march=native: "may be used uninitialized" inside its own
# AVX-512 intrinsics (as inlined into Eigen's kernels and our matrix-vector kernels) and
# -Wrestrict inside std::string concatenation (GCC bug 105329).
set_source_files_properties(gemm.cpp dense.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
set_source_files_properties(image.cpp label_normalization.cpp model_setup.cpp PROPERTIES COMPILE_OPTIONS -Wno-restrict)
