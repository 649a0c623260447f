#pragma once
// The trained network as an ONNX model, for runtimes other than ours (ONNX Runtime, TensorRT,
// OpenCV's dnn module). Written with the ONNX project's own protobuf classes (Debian's
// libonnx-dev), which stay private to this library: nothing that links seegrasp::control sees
// protobuf.
//
// The graph (docs/python.md, "ONNX export", has the table):
//   inputs   current, target   float32 [batch, C, S, S] (NCHW), C = 1 (gray) or 3 (R, G, B),
//                              S = Architecture::input_size, already normalised:
//                              x = (pixel / 255 - input_mean[c]) / input_std[c]
//   branch   the same weights on both inputs (shared initialisers features.*): Conv, Relu,
//            MaxPool as in architecture.hpp, the 6x6 adaptive average pool as a MatMul with a
//            fixed pooling matrix (left out when the last map is already 6x6), flattened (C, H, W)
//   head     Concat([current, target]) then Gemm (transB = 1) with Relu between the layers
//   output   raw     float32 [batch, 4]: the normalised [vx, vy, vz, width]; physical values are
//                    action_min + raw * (action_max - action_min) (LabelNormalization)
// The initialisers keep the model file's tensor names (features.0.weight, head.0.bias, ...).
// The graph's doc_string states the layout and normalisation; metadata_props holds every key of
// the model file's metadata (nn::model_metadata: architecture, input and label normalisation,
// the setup) plus "onnx_input_layout", "onnx_input_normalization" and "onnx_output".
//
// Dropout is an identity at inference and is not written. The export is exact up to float
// rounding: the pooling matrix's 1/(rows x cols) weights against our sum-then-divide.
// Threading: pure functions of their arguments.
#include <cstdint>
#include <filesystem>
#include <string>

#include "seegrasp/nn/model.hpp"

namespace seegrasp::onnx_export {

struct OnnxExportOptions {
  // ONNX operator set, in [13, 17] (13 is the oldest with every operator's current form and is
  // what most runtimes read; 17 the newest this ONNX library knows).
  int opset = 13;
  // Batch dimension: 0 = symbolic ("batch", any size at run time); > 0 = fixed, in [1, 65536].
  int batch = 0;

  // Throws ConfigError naming the field.
  void validate() const;
};

// The serialised ModelProto. Throws ConfigError if `options` or `model` do not validate or the
// model has no input size (a PyTorch file read without one: LoadOptions::input_size);
// FormatError for a NaN or infinite weight (Model::validate); Error if the graph would exceed
// protobuf's 2 GiB message limit.
std::string onnx_model_bytes(const nn::Model& model, const OnnxExportOptions& options = {});

// Writes onnx_model_bytes() to `path` atomically. Throws as onnx_model_bytes, and FileError
// naming the path.
void export_onnx(const nn::Model& model, const std::filesystem::path& path,
                 const OnnxExportOptions& options = {});

// The IR version written with `opset` (ONNX's table: opsets 13-14 -> IR 7, 15-17 -> IR 8).
std::int64_t ir_version_for_opset(int opset);

}  // namespace seegrasp::onnx_export
