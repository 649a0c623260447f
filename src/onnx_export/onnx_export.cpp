#include "seegrasp/onnx_export/onnx_export.hpp"

#include <onnx/onnx_pb.h>

#include <array>
#include <bit>
#include <cstring>
#include <limits>
#include <string_view>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/parameters.hpp"

namespace seegrasp::onnx_export {
namespace {

static_assert(std::endian::native == std::endian::little,
              "TensorProto raw_data is little-endian; this writer copies floats as they are");

constexpr int kMinOpset = 13;
constexpr int kMaxOpset = 17;  // the newest libonnx 1.12 (Debian 12) knows

// Names the graph's values by what they are; every node's name is its output's.
class GraphWriter {
 public:
  explicit GraphWriter(onnx::GraphProto& graph) : graph_(graph) {}

  onnx::NodeProto& node(std::string_view op, std::vector<std::string> inputs, std::string output) {
    onnx::NodeProto& n = *graph_.add_node();
    n.set_op_type(std::string(op));
    n.set_name(output);
    for (std::string& in : inputs) n.add_input(std::move(in));
    n.add_output(std::move(output));
    return n;
  }

  void floats(const std::string& name, const std::vector<std::int64_t>& dims, const float* data,
              std::size_t count) {
    onnx::TensorProto& t = *graph_.add_initializer();
    t.set_name(name);
    t.set_data_type(onnx::TensorProto::FLOAT);
    for (std::int64_t d : dims) t.add_dims(d);
    t.set_raw_data(data, count * sizeof(float));
  }

  void int64s(const std::string& name, const std::vector<std::int64_t>& values) {
    onnx::TensorProto& t = *graph_.add_initializer();
    t.set_name(name);
    t.set_data_type(onnx::TensorProto::INT64);
    t.add_dims(static_cast<std::int64_t>(values.size()));
    for (std::int64_t v : values) t.add_int64_data(v);
  }

  void value(bool input, const std::string& name, const std::vector<std::int64_t>& dims, int batch,
             const std::string& doc) {
    onnx::ValueInfoProto& v = input ? *graph_.add_input() : *graph_.add_output();
    v.set_name(name);
    v.set_doc_string(doc);
    onnx::TypeProto_Tensor& t = *v.mutable_type()->mutable_tensor_type();
    t.set_elem_type(onnx::TensorProto::FLOAT);
    onnx::TensorShapeProto& shape = *t.mutable_shape();
    if (batch > 0) {
      shape.add_dim()->set_dim_value(batch);
    } else {
      shape.add_dim()->set_dim_param("batch");
    }
    for (std::int64_t d : dims) shape.add_dim()->set_dim_value(d);
  }

 private:
  onnx::GraphProto& graph_;
};

void ints(onnx::NodeProto& n, const char* name, std::initializer_list<std::int64_t> values) {
  onnx::AttributeProto& a = *n.add_attribute();
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INTS);
  for (std::int64_t v : values) a.add_ints(v);
}

void integer(onnx::NodeProto& n, const char* name, std::int64_t value) {
  onnx::AttributeProto& a = *n.add_attribute();
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INT);
  a.set_i(value);
}

// AlexNet's convolutions: kernel, stride, padding (architecture.hpp).
struct ConvShape {
  int kernel, stride, pad;
};
constexpr std::array<ConvShape, nn::kConvLayers> kConvs = {
    {{11, 4, 2}, {5, 1, 2}, {3, 1, 1}, {3, 1, 1}, {3, 1, 1}}};
// A 3x3 stride-2 max-pool (floor mode, ONNX's default) follows these convolutions' ReLUs.
constexpr std::array<bool, nn::kConvLayers> kPoolAfter = {true, true, false, false, true};

// The adaptive pool from `side` x `side` to 6x6 followed by the (C, H, W) flatten, per channel:
// y[c, i*6 + j] = sum_{h,w} x[c, h*side + w] * P[h*side + w, i*6 + j], with PyTorch's bins
// (start floor(i*in/6), end ceil((i+1)*in/6)) and weight 1/(rows x cols) inside a bin.
std::vector<float> adaptive_pool_matrix(int side) {
  const int out = nn::kPooledSide;
  const auto begin = [&](int i) { return (i * side) / out; };
  const auto end = [&](int i) { return ((i + 1) * side + out - 1) / out; };
  std::vector<float> p(static_cast<std::size_t>(side * side * out * out), 0.0f);
  for (int i = 0; i < out; ++i) {
    for (int j = 0; j < out; ++j) {
      const int rows = end(i) - begin(i), cols = end(j) - begin(j);
      const float w = 1.0f / static_cast<float>(rows * cols);
      for (int h = begin(i); h < end(i); ++h) {
        for (int x = begin(j); x < end(j); ++x) {
          p[static_cast<std::size_t>((h * side + x) * out * out + i * out + j)] = w;
        }
      }
    }
  }
  return p;
}

// One branch on `input`; returns the name of its [batch, C5 * 36] features.
std::string write_branch(GraphWriter& g, const nn::Architecture& a, const std::string& input) {
  std::string x = input;
  for (int layer = 0; layer < nn::kConvLayers; ++layer) {
    const ConvShape& s = kConvs[static_cast<std::size_t>(layer)];
    const std::string prefix = "features." + std::to_string(nn::kConvModuleIndex[layer]);
    const std::string conv = input + "/" + prefix;
    onnx::NodeProto& c = g.node("Conv", {x, prefix + ".weight", prefix + ".bias"}, conv);
    ints(c, "kernel_shape", {s.kernel, s.kernel});
    ints(c, "strides", {s.stride, s.stride});
    ints(c, "pads", {s.pad, s.pad, s.pad, s.pad});
    x = input + "/relu" + std::to_string(layer);
    g.node("Relu", {conv}, x);
    if (kPoolAfter[static_cast<std::size_t>(layer)]) {
      const std::string pooled = input + "/maxpool" + std::to_string(layer);
      onnx::NodeProto& p = g.node("MaxPool", {x}, pooled);
      ints(p, "kernel_shape", {3, 3});
      ints(p, "strides", {2, 2});
      x = pooled;
    }
  }
  const int side = nn::branch_sides(a.input_size).pool3;
  if (side == nn::kPooledSide) {
    // The adaptive pool is the identity here (the paper's 224 px input).
    const std::string flat = input + "/features";
    integer(g.node("Flatten", {x}, flat), "axis", 1);
    return flat;
  }
  const std::string rows = input + "/pool_rows";
  g.node("Reshape", {x, "adaptive_pool.rows_shape"}, rows);
  const std::string pooled = input + "/adaptive_pool";
  g.node("MatMul", {rows, "adaptive_pool.matrix"}, pooled);
  const std::string flat = input + "/features";
  g.node("Reshape", {pooled, "adaptive_pool.features_shape"}, flat);
  return flat;
}

void write_initializers(GraphWriter& g, const nn::Model& model) {
  for (const nn::Tensor& t : model.weights.tensors()) {
    g.floats(t.name, t.shape, t.data(), t.size());
  }
  const nn::Architecture& a = model.architecture;
  const int side = nn::branch_sides(a.input_size).pool3;
  if (side != nn::kPooledSide) {
    const std::int64_t c5 = a.branch_channels()[nn::kConvLayers - 1];
    const std::vector<float> p = adaptive_pool_matrix(side);
    const std::int64_t cells = nn::kPooledSide * nn::kPooledSide;
    g.floats("adaptive_pool.matrix", {std::int64_t{side} * side, cells}, p.data(), p.size());
    g.int64s("adaptive_pool.rows_shape", {-1, std::int64_t{side} * side});
    g.int64s("adaptive_pool.features_shape", {-1, c5 * cells});
  }
}

void write_head(GraphWriter& g, const nn::Architecture& a, const std::string& current,
                const std::string& target) {
  std::string x = "head/input";
  integer(g.node("Concat", {current, target}, x), "axis", 1);
  const int layers = a.head_layers();
  for (int layer = 0; layer < layers; ++layer) {
    const std::string prefix = "head." + std::to_string(layer);
    const bool last = layer + 1 == layers;
    const std::string y = last ? "raw" : "head/gemm" + std::to_string(layer);
    onnx::NodeProto& gemm = g.node("Gemm", {x, prefix + ".weight", prefix + ".bias"}, y);
    integer(gemm, "transB", 1);
    if (last) break;
    x = "head/relu" + std::to_string(layer);
    g.node("Relu", {y}, x);
  }
}

std::string layout_text(const nn::Architecture& a) {
  const std::string s = std::to_string(a.input_size);
  return "NCHW float32 [batch, " + std::to_string(a.input_channels()) + ", " + s + ", " + s +
         "], channels " + (a.pixel_format == nn::PixelFormat::Gray ? "gray" : "R, G, B") +
         ", rows top to bottom";
}

constexpr std::string_view kNormalizationText =
    "x = (pixel / 255 - input_mean[c]) / input_std[c], pixel in 0..255 "
    "(input_mean and input_std in this file's metadata)";
constexpr std::string_view kOutputText =
    "raw float32 [batch, 4]: normalised [vx, vy, vz, width]; physical = action_min + raw * "
    "(action_max - action_min) per component (metadata), vx, vy, vz in m/s in the camera "
    "frame";
constexpr std::string_view kYawOutputText =
    "raw float32 [batch, 5]: normalised [vx, vy, vz, width, yaw_rate]; the first four as "
    "physical = action_min + raw * (action_max - action_min) (metadata), vx, vy, vz in m/s in "
    "the camera frame; yaw_rate = (2 raw - 1) * yaw_rate_limit (metadata), rad/s about the "
    "optical axis";

std::string output_text(const nn::Architecture& a) {
  return std::string(a.yaw_output ? kYawOutputText : kOutputText);
}

void write_metadata(onnx::ModelProto& proto, const nn::Model& model) {
  const auto add = [&](const std::string& key, const std::string& value) {
    onnx::StringStringEntryProto& p = *proto.add_metadata_props();
    p.set_key(key);
    p.set_value(value);
  };
  for (const auto& [key, value] : nn::model_metadata(model)) add(key, value);
  add("onnx_input_layout", layout_text(model.architecture));
  add("onnx_input_normalization", std::string(kNormalizationText));
  add("onnx_output", output_text(model.architecture));
}

}  // namespace

void OnnxExportOptions::validate() const {
  constexpr std::string_view kWhere = "OnnxExportOptions";
  if (opset < kMinOpset || opset > kMaxOpset) {
    check::fail(kWhere, "opset", opset, "an integer in [13, 17]");
  }
  if (batch < 0 || batch > 65536) {
    check::fail(kWhere, "batch", batch, "0 (symbolic) or an integer in [1, 65536]");
  }
}

std::int64_t ir_version_for_opset(int opset) { return opset <= 14 ? 7 : 8; }

std::string onnx_model_bytes(const nn::Model& model, const OnnxExportOptions& options) {
  options.validate();
  model.validate();
  const nn::Architecture& a = model.architecture;
  if (a.input_size == 0) {
    throw ConfigError(
        "ONNX export: the model records no input size (a file written without "
        "metadata): load it with LoadOptions::input_size");
  }
  onnx::ModelProto proto;
  proto.set_ir_version(ir_version_for_opset(options.opset));
  onnx::OperatorSetIdProto& opset = *proto.add_opset_import();
  opset.set_domain("");
  opset.set_version(options.opset);
  proto.set_producer_name("seegrasp");
  proto.set_model_version(1);
  proto.set_doc_string("seegrasp's Siamese AlexNet: (current, target) -> [vx, vy, vz, width]");

  onnx::GraphProto& graph = *proto.mutable_graph();
  graph.set_name("seegrasp_siamese_alexnet");
  const std::string input_doc = layout_text(a) + "; normalised: " + std::string(kNormalizationText);
  graph.set_doc_string("inputs current and target: " + input_doc + ". output " +
                       output_text(a) + ".");
  GraphWriter g(graph);
  const std::int64_t c = a.input_channels(), s = a.input_size;
  g.value(true, "current", {c, s, s}, options.batch, "the camera's iconic image now; " + input_doc);
  g.value(true, "target", {c, s, s}, options.batch, "the target image; " + input_doc);
  g.value(false, "raw", {a.outputs()}, options.batch, output_text(a));
  write_initializers(g, model);
  const std::string current = write_branch(g, a, "current");
  const std::string target = write_branch(g, a, "target");
  write_head(g, a, current, target);
  write_metadata(proto, model);

  const std::size_t bytes = proto.ByteSizeLong();
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw Error("ONNX export: the model needs " + std::to_string(bytes >> 20) +
                " MiB, beyond protobuf's 2 GiB message limit");
  }
  std::string out;
  if (!proto.SerializeToString(&out)) throw Error("ONNX export: protobuf could not serialise");
  return out;
}

void export_onnx(const nn::Model& model, const std::filesystem::path& path,
                 const OnnxExportOptions& options) {
  write_file_atomically(path, onnx_model_bytes(model, options));
}

}  // namespace seegrasp::onnx_export
