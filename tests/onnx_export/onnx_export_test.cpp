// The ONNX export read back: the checker and strict shape inference accept it, the branches share
// one set of weights under the model file's names, the metadata says what the model file says,
// and bad options or models are refused before anything is written.
#include "seegrasp/onnx_export/onnx_export.hpp"

#include <gtest/gtest.h>
#include <onnx/checker.h>
#include <onnx/onnx_pb.h>
#include <onnx/shape_inference/implementation.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::onnx_export {
namespace {

namespace fs = std::filesystem;

// The quick preset (its 2x2 last map goes through the pooling matrix) and a small model of the
// paper's geometry (224 px RGB: the last map is 6x6, the pool an identity).
nn::Model quick_model() { return nn::Model::random(nn::Architecture::quick(), 3); }
nn::Model paper_shaped_model() {
  nn::Architecture a = nn::Architecture::paper();
  a.width_multiplier = 0.125;
  a.head_hidden = {32, 16};
  return nn::Model::random(a, 4);
}

onnx::ModelProto parsed(const std::string& bytes) {
  onnx::ModelProto proto;
  EXPECT_TRUE(proto.ParseFromString(bytes));
  return proto;
}

std::vector<std::int64_t> dims_of(const onnx::ValueInfoProto& v) {
  std::vector<std::int64_t> dims;
  for (const auto& d : v.type().tensor_type().shape().dim()) {
    dims.push_back(d.has_dim_value() ? d.dim_value() : -1);
  }
  return dims;
}

void expect_checked_with_output_shape(onnx::ModelProto proto, std::int64_t batch) {
  ASSERT_NO_THROW(onnx::checker::check_model(proto));
  // Strict: a node whose shapes do not fit its inputs throws here.
  onnx::shape_inference::InferShapes(proto, onnx::OpSchemaRegistry::Instance(),
                                     onnx::ShapeInferenceOptions(true, 1, true));
  ASSERT_EQ(proto.graph().output_size(), 1);
  EXPECT_EQ(dims_of(proto.graph().output(0)), (std::vector<std::int64_t>{batch, 4}));
}

TEST(OnnxExport, TheCheckerAndStrictShapeInferenceAcceptBothPresets) {
  for (const nn::Model& model : {quick_model(), paper_shaped_model()}) {
    const onnx::ModelProto proto = parsed(onnx_model_bytes(model));
    EXPECT_EQ(proto.ir_version(), 7);
    ASSERT_EQ(proto.opset_import_size(), 1);
    EXPECT_EQ(proto.opset_import(0).version(), 13);
    expect_checked_with_output_shape(proto, -1);
    const std::int64_t c = model.architecture.input_channels(), s = model.architecture.input_size;
    ASSERT_EQ(proto.graph().input_size(), 2);
    EXPECT_EQ(proto.graph().input(0).name(), "current");
    EXPECT_EQ(proto.graph().input(1).name(), "target");
    EXPECT_EQ(dims_of(proto.graph().input(0)), (std::vector<std::int64_t>{-1, c, s, s}));
    EXPECT_EQ(proto.graph().input(0).type().tensor_type().shape().dim(0).dim_param(), "batch");
  }
}

TEST(OnnxExport, BothBranchesUseOneCopyOfTheWeightsUnderTheModelFilesNames) {
  const nn::Model model = quick_model();
  const onnx::ModelProto proto = parsed(onnx_model_bytes(model));
  std::map<std::string, const onnx::TensorProto*> initialisers;
  for (const auto& t : proto.graph().initializer()) {
    EXPECT_TRUE(initialisers.emplace(t.name(), &t).second) << t.name() << " twice";
  }
  for (const nn::Tensor& t : model.weights.tensors()) {
    ASSERT_TRUE(initialisers.count(t.name)) << t.name;
    const onnx::TensorProto& p = *initialisers.at(t.name);
    EXPECT_EQ(std::vector<std::int64_t>(p.dims().begin(), p.dims().end()), t.shape) << t.name;
    ASSERT_EQ(p.raw_data().size(), t.size() * sizeof(float)) << t.name;
    EXPECT_EQ(std::memcmp(p.raw_data().data(), t.data(), p.raw_data().size()), 0) << t.name;
  }
  // Every weight beyond the model's own is the adaptive pool's (the quick preset needs it).
  EXPECT_EQ(initialisers.size(), model.weights.tensor_count() + 3);
  EXPECT_TRUE(initialisers.count("adaptive_pool.matrix"));
  std::map<std::string, int> conv_uses;
  for (const auto& n : proto.graph().node()) {
    if (n.op_type() == "Conv") ++conv_uses[n.input(1)];
  }
  ASSERT_EQ(conv_uses.size(), 5u);
  for (const auto& [weight, uses] : conv_uses) EXPECT_EQ(uses, 2) << weight;
}

TEST(OnnxExport, ThePaperGeometryNeedsNoPoolingMatrix) {
  const onnx::ModelProto proto = parsed(onnx_model_bytes(paper_shaped_model()));
  for (const auto& n : proto.graph().node()) EXPECT_NE(n.op_type(), "MatMul") << n.name();
  for (const auto& t : proto.graph().initializer()) {
    EXPECT_EQ(t.name().rfind("adaptive_pool", 0), std::string::npos) << t.name();
  }
}

TEST(OnnxExport, MetadataHoldsTheModelFilesKeysAndTheInputLayout) {
  nn::Model model = quick_model();
  model.setup = nn::ModelSetup{.gripper_max_width = 0.08};
  model.label_normalization = nn::LabelNormalization{{-0.3, -0.3, -0.3, 0.0}, {0.3, 0.3, 0.3, 1}};
  const onnx::ModelProto proto = parsed(onnx_model_bytes(model));
  std::map<std::string, std::string> props;
  for (const auto& p : proto.metadata_props()) props[p.key()] = p.value();
  for (const auto& [key, value] : nn::model_metadata(model)) {
    ASSERT_TRUE(props.count(key)) << key;
    EXPECT_EQ(props.at(key), value) << key;
  }
  EXPECT_EQ(props.at("gripper_max_width"), nn::model_metadata(model).at("gripper_max_width"));
  EXPECT_NE(props.at("onnx_input_layout").find("NCHW float32 [batch, 1, 96, 96]"),
            std::string::npos);
  EXPECT_NE(props.at("onnx_input_normalization").find("pixel / 255 - input_mean"),
            std::string::npos);
  EXPECT_NE(proto.graph().doc_string().find("NCHW"), std::string::npos);
  EXPECT_EQ(proto.producer_name(), "seegrasp");
}

TEST(OnnxExport, AFixedBatchAndANewerOpsetAreWrittenAsAsked) {
  const onnx::ModelProto proto = parsed(onnx_model_bytes(quick_model(), {.opset = 17, .batch = 3}));
  EXPECT_EQ(proto.opset_import(0).version(), 17);
  EXPECT_EQ(proto.ir_version(), 8);
  expect_checked_with_output_shape(proto, 3);
  EXPECT_EQ(dims_of(proto.graph().input(1)), (std::vector<std::int64_t>{3, 1, 96, 96}));
}

template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "nothing thrown";
  return {};
}

TEST(OnnxExport, RefusesBadOptionsNamingTheField) {
  const nn::Model model = quick_model();
  EXPECT_EQ(message_of<ConfigError>([&] { onnx_model_bytes(model, {.opset = 12}); }),
            "OnnxExportOptions.opset = 12: expected an integer in [13, 17]");
  EXPECT_EQ(message_of<ConfigError>([&] { onnx_model_bytes(model, {.opset = 18}); }),
            "OnnxExportOptions.opset = 18: expected an integer in [13, 17]");
  EXPECT_EQ(message_of<ConfigError>([&] { onnx_model_bytes(model, {.batch = -1}); }),
            "OnnxExportOptions.batch = -1: expected 0 (symbolic) or an integer in [1, 65536]");
}

TEST(OnnxExport, RefusesAModelWithoutInputSizeOrWithANonFiniteWeight) {
  nn::Model no_size = quick_model();
  no_size.architecture.input_size = 0;
  EXPECT_NE(message_of<ConfigError>([&] { onnx_model_bytes(no_size); }).find("no input size"),
            std::string::npos);
  nn::Model nan = quick_model();
  nan.weights.head_bias(0).values[2] = std::nanf("");
  EXPECT_NO_FATAL_FAILURE(message_of<FormatError>([&] { onnx_model_bytes(nan); }));
}

TEST(OnnxExport, WritesTheFileAtomicallyAndNamesAFolderItCannotWrite) {
  const fs::path dir =
      fs::temp_directory_path() / ("seegrasp-onnx-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const nn::Model model = quick_model();
  export_onnx(model, dir / "m.onnx");
  EXPECT_EQ(read_file(dir / "m.onnx", 1u << 30), onnx_model_bytes(model));
  EXPECT_FALSE(fs::exists(temporary_path_for(dir / "m.onnx")));
  const std::string message =
      message_of<FileError>([&] { export_onnx(model, dir / "missing" / "m.onnx"); });
  EXPECT_NE(message.find("missing"), std::string::npos) << message;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seegrasp::onnx_export
