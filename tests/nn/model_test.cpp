// Architecture config, label normalisation, and model files: round trip, PyTorch-written files
// without metadata, and every refusal naming the file and the tensor or key.
#include "seegrasp/nn/model.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/safetensors.hpp"

namespace seegrasp::nn {
namespace {

namespace fs = std::filesystem;

Architecture small() {
  return Architecture{.input_size = 64,
                      .pixel_format = PixelFormat::Rgb,
                      .width_multiplier = 0.125,
                      .head_hidden = {16, 8},
                      .dropout = 0.25};
}

class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("seegrasp-nn-model-test-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path path(const std::string& name) const { return dir_ / name; }

  // Writes `model`'s tensors with `edit` applied to the list and `metadata` as given.
  void write_raw(const fs::path& file, const Model& model,
                 const std::map<std::string, std::string>& metadata,
                 const std::function<void(std::vector<safetensors::TensorToWrite>&)>& edit = {}) {
    std::vector<safetensors::TensorToWrite> tensors;
    for (const auto& t : model.weights.tensors()) {
      tensors.push_back({t.name, {t.shape.begin(), t.shape.end()}, t.span()});
    }
    if (edit) edit(tensors);
    safetensors::write(file, tensors, metadata);
  }

  template <typename F>
  std::string error_of(F&& f) {
    try {
      f();
    } catch (const FormatError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no FormatError";
    return {};
  }

  fs::path dir_;
};

TEST(Architecture, PresetsValidateAndPaperHasTheIssuesShape) {
  const Architecture paper = Architecture::paper();
  paper.validate();
  EXPECT_EQ(paper.input_size, 224);
  EXPECT_EQ(paper.pixel_format, PixelFormat::Rgb);
  EXPECT_EQ(paper.branch_channels(), (std::array<int, 5>{64, 192, 384, 256, 256}));
  EXPECT_EQ(paper.head_layers(), 6);
  EXPECT_EQ(paper.head_in(0), 18432);
  EXPECT_EQ(paper.head_out(5), 4);
  EXPECT_EQ(paper.parameter_count(), 99'227'012);
  EXPECT_EQ(Parameters(paper).element_count(), paper.parameter_count());
  const Architecture quick = Architecture::quick();
  quick.validate();
  EXPECT_EQ(quick.branch_channels(), (std::array<int, 5>{16, 48, 96, 64, 64}));
  EXPECT_EQ(quick.input_channels(), 1);
  EXPECT_EQ(Architecture::preset("quick"), quick);
  EXPECT_THROW(Architecture::preset("fast"), ConfigError);
}

TEST(Architecture, ValidateNamesTheBadField) {
  const auto message = [](Architecture a) {
    try {
      a.validate();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Architecture a = small();
  a.input_size = 62;
  EXPECT_NE(message(a).find("architecture.input_size = 62"), std::string::npos) << message(a);
  a = small();
  a.dropout = 1.0;
  EXPECT_NE(message(a).find("architecture.dropout"), std::string::npos);
  a = small();
  a.head_hidden = {16, 0};
  EXPECT_NE(message(a).find("architecture.head_hidden[1]"), std::string::npos);
  a = small();
  a.width_multiplier = 0;
  EXPECT_NE(message(a).find("architecture.width_multiplier"), std::string::npos);
}

TEST(Architecture, BranchSidesFollowFloorModeDownToTheSmallestInput) {
  const BranchSides s224 = branch_sides(224);
  EXPECT_EQ(s224.conv1, 55);
  EXPECT_EQ(s224.pool1, 27);
  EXPECT_EQ(s224.pool2, 13);
  EXPECT_EQ(s224.pool3, 6);
  const BranchSides s63 = branch_sides(kMinInputSize);
  EXPECT_EQ(s63.pool3, 1);  // upsampled 1x1 -> 6x6 by the adaptive pool
}

TEST(LabelNormalization, MapsRawOutputsToPhysicalUnitsAndBack) {
  const LabelNormalization n{{-0.2, -0.2, -0.3, 0.0}, {0.2, 0.2, 0.0, 0.08}};
  n.validate();
  const auto physical = n.to_physical({0.5f, 0.0f, 1.0f, 0.25f});
  EXPECT_NEAR(physical[0], 0.0, 1e-7);
  EXPECT_NEAR(physical[1], -0.2, 1e-7);
  EXPECT_NEAR(physical[2], 0.0, 1e-7);
  EXPECT_NEAR(physical[3], 0.02, 1e-7);
  const auto back = n.to_normalized(physical);
  EXPECT_NEAR(back[3], 0.25f, 1e-6f);
  EXPECT_THROW((LabelNormalization{{0, 0, 0, 1}, {1, 1, 1, 1}}.validate()), ConfigError);
  EXPECT_THROW((LabelNormalization{{0, 0, NAN, 0}, {1, 1, 1, 1}}.validate()), ConfigError);
}

TEST_F(ModelFile, RoundTripKeepsWeightsBitForBitAndAllMetadata) {
  Model model = Model::random(small(), 3);
  model.input_normalization = {{0.485f, 0.456f, 0.406f}, {0.229f, 0.224f, 0.225f}};
  model.label_normalization = LabelNormalization{{-0.1, -0.1, -0.25, 0.0}, {0.1, 0.1, 0.0, 1.0}};
  model.extra_metadata["trainer_config"] = R"({"epochs": 3})";
  save_model(model, path("m.safetensors"));
  const Model back = load_model(path("m.safetensors"));
  EXPECT_EQ(back.architecture, model.architecture);
  EXPECT_EQ(back.input_normalization, model.input_normalization);
  ASSERT_TRUE(back.label_normalization.has_value());
  EXPECT_EQ(*back.label_normalization, *model.label_normalization);
  EXPECT_EQ(back.extra_metadata, model.extra_metadata);
  ASSERT_TRUE(back.weights.same_layout(model.weights));
  for (std::size_t i = 0; i < back.weights.tensor_count(); ++i) {
    EXPECT_EQ(back.weights.tensors()[i].values, model.weights.tensors()[i].values);
  }
  // Atomic write: nothing but the model is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
  const auto meta = safetensors::Reader::open(path("m.safetensors")).metadata();
  EXPECT_EQ(meta.at("pixel_format"), "rgb");
  EXPECT_EQ(meta.at("input_size"), "64");
  EXPECT_EQ(meta.at("head_hidden"), "[16,8]");
  EXPECT_EQ(meta.at("action_max"), "[0.10000000000000001,0.10000000000000001,0,1]");
}

TEST_F(ModelFile, TensorNamesAreTorchvisionsAndTheHeads) {
  const Parameters p(small());
  std::vector<std::string> names;
  for (const auto& t : p.tensors()) names.push_back(t.name);
  EXPECT_EQ(names.front(), "features.0.weight");
  EXPECT_EQ(names[2], "features.3.weight");
  EXPECT_EQ(names[4], "features.6.weight");
  EXPECT_EQ(names[6], "features.8.weight");
  EXPECT_EQ(names[8], "features.10.weight");
  EXPECT_EQ(names[10], "head.0.weight");
  EXPECT_EQ(names.back(), "head.2.bias");
  EXPECT_EQ(p.head_weight(0).shape, (std::vector<std::int64_t>{16, 2 * 32 * 36}));
}

TEST_F(ModelFile, FileWithoutMetadataGetsItsArchitectureFromTheShapes) {
  Architecture gray = small();
  gray.pixel_format = PixelFormat::Gray;
  const Model model = Model::random(gray, 4);
  write_raw(path("torch.safetensors"), model, {{"format", "pt"}});
  const Model back = load_model(path("torch.safetensors"), {.input_size = 80});
  EXPECT_EQ(back.architecture.pixel_format, PixelFormat::Gray);
  EXPECT_EQ(back.architecture.width_multiplier, 0.125);
  EXPECT_EQ(back.architecture.head_hidden, (std::vector<int>{16, 8}));
  EXPECT_EQ(back.architecture.input_size, 80);
  EXPECT_EQ(back.architecture.dropout, 0.0);
  EXPECT_TRUE(back.input_normalization.is_identity());
  EXPECT_FALSE(back.label_normalization.has_value());
  EXPECT_EQ(back.extra_metadata.at("format"), "pt");
  EXPECT_EQ(load_model(path("torch.safetensors")).architecture.input_size, 0);
  EXPECT_EQ(back.weights.tensors()[3].values, model.weights.tensors()[3].values);
}

TEST_F(ModelFile, RefusesAWrongShapeNamingFileTensorAndShapes) {
  const Model model = Model::random(small(), 5);
  Architecture gray = small();
  gray.pixel_format = PixelFormat::Gray;
  const Model gray_model = Model::random(gray, 5);
  // RGB metadata over gray weights.
  auto meta = model_metadata(model);
  write_raw(path("bad.safetensors"), gray_model, meta);
  const std::string message = error_of([&] { load_model(path("bad.safetensors")); });
  EXPECT_NE(message.find("bad.safetensors: tensor features.0.weight has shape [8,1,11,11], "
                         "expected [8,3,11,11]"),
            std::string::npos)
      << message;
  // Without metadata: a later tensor that disagrees with features.0.weight.
  write_raw(path("bad2.safetensors"), model, {}, [&](auto& tensors) {
    tensors[2].shape = {24, 8, 3, 3};
    tensors[2].data = tensors[2].data.first(24 * 8 * 9);
  });
  const std::string m2 = error_of([&] { load_model(path("bad2.safetensors")); });
  EXPECT_NE(m2.find("tensor features.3.weight has shape [24,8,3,3], expected [24,8,5,5] for a "
                    "3-channel model of width x0.125"),
            std::string::npos)
      << m2;
}

TEST_F(ModelFile, RefusesNonFiniteWeights) {
  Model model = Model::random(small(), 6);
  model.weights.head_weight(1).values[7] = NAN;
  // save_model refuses it; write the file by hand.
  EXPECT_THROW(save_model(model, path("nan.safetensors")), FormatError);
  write_raw(path("nan.safetensors"), model, model_metadata(model));
  const std::string message = error_of([&] { load_model(path("nan.safetensors")); });
  EXPECT_NE(message.find("nan.safetensors: tensor head.1.weight has a non-finite value (NaN) at "
                         "element 7"),
            std::string::npos)
      << message;
  model.weights.head_weight(1).values[7] = INFINITY;
  write_raw(path("inf.safetensors"), model, model_metadata(model));
  EXPECT_NE(error_of([&] { load_model(path("inf.safetensors")); }).find("(Inf)"),
            std::string::npos);
}

TEST_F(ModelFile, RefusesMissingAndUnexpectedTensors) {
  const Model model = Model::random(small(), 7);
  write_raw(path("missing.safetensors"), model, model_metadata(model),
            [](auto& tensors) { tensors.erase(tensors.begin() + 13); });
  EXPECT_NE(error_of([&] {
              load_model(path("missing.safetensors"));
            }).find("missing.safetensors: tensor head.1.bias missing"),
            std::string::npos);
  std::vector<float> extra(4, 0.0f);
  write_raw(path("extra.safetensors"), model, model_metadata(model), [&](auto& tensors) {
    tensors.push_back({"classifier.1.weight", {4}, extra});
  });
  EXPECT_NE(error_of([&] {
              load_model(path("extra.safetensors"));
            }).find("unexpected tensor \"classifier.1.weight\""),
            std::string::npos);
}

TEST_F(ModelFile, RefusesBadMetadataNamingTheKey) {
  const Model model = Model::random(small(), 8);
  auto meta = model_metadata(model);
  meta["pixel_format"] = "bgr";
  write_raw(path("fmt.safetensors"), model, meta);
  EXPECT_NE(error_of([&] {
              load_model(path("fmt.safetensors"));
            }).find("metadata pixel_format = \"bgr\": expected gray or rgb"),
            std::string::npos);
  meta = model_metadata(model);
  meta["input_std"] = "[0.2,0,0.2]";
  write_raw(path("std.safetensors"), model, meta);
  EXPECT_NE(error_of([&] { load_model(path("std.safetensors")); }).find("metadata input_std"),
            std::string::npos);
  meta = model_metadata(model);
  meta["action_min"] = "[0,0,0]";
  meta["action_max"] = "[1,1,1,1]";
  write_raw(path("act.safetensors"), model, meta);
  EXPECT_NE(error_of([&] {
              load_model(path("act.safetensors"));
            }).find("metadata action_min = \"[0,0,0]\": expected a JSON list of 4 numbers"),
            std::string::npos);
  meta = model_metadata(model);
  meta.erase("head_hidden");
  write_raw(path("key.safetensors"), model, meta);
  EXPECT_NE(error_of([&] {
              load_model(path("key.safetensors"));
            }).find("metadata key head_hidden missing"),
            std::string::npos);
}

// Bounds no controller could mean (a vx of 4e307 m/s) are refused, naming the key.
TEST_F(ModelFile, RefusesLabelBoundsBeyondWhatAModelCanMean) {
  const Model model = Model::random(small(), 8);
  auto meta = model_metadata(model);
  meta["action_min"] = "[-0.1,-0.1,-0.1,0]";
  meta["action_max"] = "[1e308,0.1,0.1,1]";
  write_raw(path("fast.safetensors"), model, meta);
  EXPECT_NE(error_of([&] {
              load_model(path("fast.safetensors"));
            }).find("metadata action_max = \"[1e308,0.1,0.1,1]\": expected velocity bounds "
                    "within +-10 m/s"),
            std::string::npos);
  meta["action_max"] = "[0.1,0.1,0.1,5]";
  write_raw(path("wide.safetensors"), model, meta);
  EXPECT_NE(error_of([&] { load_model(path("wide.safetensors")); }).find("width bounds within"),
            std::string::npos);
  EXPECT_THROW((LabelNormalization{{-11, 0, 0, 0}, {1, 1, 1, 1}}.validate()), ConfigError);
}

// Every file save_model writes carries each tensor's CRC-32C: a weight byte changed afterwards is
// refused at load, naming the tensor (a changed byte used to load and predict differently).
TEST_F(ModelFile, RefusesAWeightByteChangedAfterSaving) {
  const Model model = Model::random(small(), 12);
  save_model(model, path("m.safetensors"));
  std::string bytes = read_file(path("m.safetensors"), 64 << 20);
  const auto reader = safetensors::Reader::open(path("m.safetensors"));
  const safetensors::TensorInfo* head = reader.header().find("head.1.weight");
  ASSERT_NE(head, nullptr);
  const std::uint64_t buffer_start = bytes.size() - reader.header().tensors.back().end;
  bytes[buffer_start + head->begin + 5] ^= 0x40;
  write_file_atomically(path("m.safetensors"), bytes);
  const std::string message = error_of([&] { load_model(path("m.safetensors")); });
  EXPECT_NE(message.find("tensor \"head.1.weight\": its bytes have CRC-32C"), std::string::npos)
      << message;
}

TEST_F(ModelFile, ExtraMetadataCannotShadowTheFormatsKeys) {
  Model model = Model::random(small(), 9);
  model.extra_metadata["pixel_format"] = "gray";
  EXPECT_THROW(save_model(model, path("x.safetensors")), ConfigError);
}

TEST_F(ModelFile, YawOutputAndEllipseRoundTripAndOlderFilesHaveNeither) {
  Architecture a = small();
  a.yaw_output = true;
  Model model = Model::random(a, 3);
  model.label_normalization = LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  EXPECT_THROW(model.validate(), ConfigError) << "a yaw network needs the yaw's label range";
  model.label_normalization->yaw_rate_limit = 0.8;
  model.setup = ModelSetup{};
  model.setup->iconic_shape = vision::IconicShape::Ellipse;
  model.setup->min_elongation = 1.2;
  save_model(model, path("yaw.safetensors"));
  const Model back = load_model(path("yaw.safetensors"));
  EXPECT_TRUE(back.architecture.yaw_output);
  EXPECT_EQ(back.architecture.outputs(), 5);
  EXPECT_EQ(back.weights.head_weight(back.architecture.head_layers() - 1).shape[0], 5);
  EXPECT_EQ(back.label_normalization->yaw_rate_limit, 0.8);
  EXPECT_EQ(*back.setup, *model.setup);
  const auto meta = safetensors::Reader::open(path("yaw.safetensors")).metadata();
  EXPECT_EQ(meta.at("outputs"), "vx,vy,vz,width,yaw_rate");
  EXPECT_EQ(meta.at("iconic_shape"), "ellipse");
  EXPECT_NEAR(back.label_normalization->yaw_to_physical(1.0f), 0.8, 1e-12);
  EXPECT_NEAR(back.label_normalization->yaw_to_physical(back.label_normalization->yaw_to_normalized(-0.3)),
              -0.3, 1e-6);

  // A file from before the yaw output: no "outputs" key, four outputs, the disc.
  Model old = Model::random(small(), 3);
  old.label_normalization = LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  old.setup = ModelSetup{};
  auto old_meta = model_metadata(old);
  old_meta.erase("outputs");
  write_raw(path("old.safetensors"), old, old_meta);
  const Model four = load_model(path("old.safetensors"));
  EXPECT_FALSE(four.architecture.yaw_output);
  EXPECT_FALSE(four.label_normalization->has_yaw());
  EXPECT_EQ(four.setup->iconic_shape, vision::IconicShape::Disc);

  // The output set and the yaw's range come together; the tensors must have the rows.
  auto meta5 = model_metadata(model);
  meta5.erase("yaw_rate_limit");
  write_raw(path("no_limit.safetensors"), model, meta5);
  EXPECT_NE(error_of([&] { load_model(path("no_limit.safetensors")); }).find("yaw_rate_limit"),
            std::string::npos);
  auto meta_bad = model_metadata(model);
  meta_bad["outputs"] = "vx,vy,vz,width,roll";
  write_raw(path("bad.safetensors"), model, meta_bad);
  EXPECT_NE(error_of([&] { load_model(path("bad.safetensors")); }).find("metadata outputs"),
            std::string::npos);
  write_raw(path("rows.safetensors"), old, model_metadata(model));
  EXPECT_NE(error_of([&] { load_model(path("rows.safetensors")); }).find("head."), std::string::npos);
  // Without metadata, the last layer's rows tell.
  write_raw(path("torch.safetensors"), model, {});
  EXPECT_TRUE(load_model(path("torch.safetensors"), {.input_size = 64}).architecture.yaw_output);
}

TEST_F(ModelFile, SetupRoundTripsAndAFileWithoutItHasNone) {
  Model model = Model::random(small(), 3);
  model.label_normalization = LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  save_model(model, path("old.safetensors"));
  EXPECT_FALSE(load_model(path("old.safetensors")).setup.has_value());

  model.setup = ModelSetup{.gripper_max_width = 0.08,
                           .camera_fov_deg_min = 60.0,
                           .camera_fov_deg_max = 140.0,
                           .target_radius_fraction = 0.25};
  save_model(model, path("m.safetensors"));
  const Model back = load_model(path("m.safetensors"));
  ASSERT_TRUE(back.setup.has_value());
  EXPECT_EQ(*back.setup, *model.setup);
  EXPECT_TRUE(back.extra_metadata.empty());
  const auto meta = safetensors::Reader::open(path("m.safetensors")).metadata();
  EXPECT_EQ(meta.at("gripper_max_width"), "0.080000000000000002");
  EXPECT_EQ(meta.at("width_label"), "opening_fraction");
  EXPECT_EQ(meta.at("object_width"), "extent_between_pads");
  EXPECT_EQ(meta.at("camera_fov_deg"), "[60,140]");
  EXPECT_EQ(meta.at("target_radius_fraction"), "0.25");
  EXPECT_FALSE(meta.count("target_reference_fov_deg")) << "a fixed target writes no reference";
  EXPECT_FALSE(back.setup->per_camera_target());
  // Per-camera targets: the optional key round-trips.
  model.setup->target_reference_fov_deg = 70.0;
  save_model(model, path("per_camera.safetensors"));
  const Model per_camera = load_model(path("per_camera.safetensors"));
  ASSERT_TRUE(per_camera.setup.has_value());
  EXPECT_EQ(*per_camera.setup, *model.setup);
  EXPECT_TRUE(per_camera.setup->per_camera_target());
  EXPECT_EQ(safetensors::Reader::open(path("per_camera.safetensors"))
                .metadata()
                .at("target_reference_fov_deg"),
            "70");
  model.setup->target_reference_fov_deg = 0.0;
  EXPECT_FALSE(meta.count("bracket_reach")) << "a per-object mount writes no bracket";
  // A bracket and its size classes round-trip; a partial set is refused.
  model.setup->bracket_reach = 0.095;
  model.setup->size_classes = 2;
  model.setup->size_min = 0.025;
  model.setup->size_max = 0.035;
  save_model(model, path("bracket.safetensors"));
  const Model bracket = load_model(path("bracket.safetensors"));
  ASSERT_TRUE(bracket.setup.has_value());
  EXPECT_EQ(*bracket.setup, *model.setup);
  const auto bracket_meta = safetensors::Reader::open(path("bracket.safetensors")).metadata();
  EXPECT_EQ(bracket_meta.at("bracket_reach"), "0.095000000000000001");
  EXPECT_EQ(bracket_meta.at("size_classes"), "2");
  EXPECT_EQ(bracket_meta.at("size_range"), "[0.025000000000000001,0.035000000000000003]");
  model.setup = ModelSetup{.gripper_max_width = 0.08,
                           .camera_fov_deg_min = 60.0,
                           .camera_fov_deg_max = 140.0,
                           .target_radius_fraction = 0.25};
  // The format's own keys cannot be smuggled in as extra metadata.
  model.extra_metadata["gripper_max_width"] = "0.1";
  EXPECT_THROW(save_model(model, path("x.safetensors")), ConfigError);
}

TEST_F(ModelFile, RefusesAPartialOrInvalidSetupNamingTheKey) {
  Model model = Model::random(small(), 3);
  model.setup = ModelSetup{};
  const auto good = model_metadata(model);
  struct Case {
    const char* key;
    const char* value;  // nullptr: the key is left out
    const char* expected;
  };
  const Case cases[] = {
      {"gripper_max_width", nullptr, "metadata key gripper_max_width missing"},
      {"camera_fov_deg", nullptr, "metadata key camera_fov_deg missing"},
      {"gripper_max_width", "-0.1", "ModelSetup.gripper_max_width"},
      {"gripper_max_width", "wide", "metadata gripper_max_width"},
      {"width_label", "metres", "width_label = \"metres\""},
      {"object_width", "radius", "object_width = \"radius\""},
      {"camera_fov_deg", "[70]", "metadata camera_fov_deg"},
      {"camera_fov_deg", "[140,60]", "ModelSetup.camera_fov_deg_max"},
      {"camera_fov_deg", "[0,70]", "ModelSetup.camera_fov_deg_min"},
      {"target_radius_fraction", "0.7", "ModelSetup.target_radius_fraction"},
      {"target_reference_fov_deg", "200", "ModelSetup.target_reference_fov_deg"},
      {"target_reference_fov_deg", "-70", "ModelSetup.target_reference_fov_deg"},
      {"target_reference_fov_deg", "wide", "metadata target_reference_fov_deg"},
      {"bracket_reach", "0.095", "bracket_reach, size_classes and size_range come together"},
  };
  for (const Case& c : cases) {
    auto meta = good;
    if (c.value) {
      meta[c.key] = c.value;
    } else {
      meta.erase(c.key);
    }
    write_raw(path("bad.safetensors"), model, meta);
    const std::string message = error_of([&] { load_model(path("bad.safetensors")); });
    EXPECT_NE(message.find("bad.safetensors"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.key << ": " << message;
  }  // The optional key alone, without the setup it belongs to.
  Model bare = Model::random(small(), 3);
  auto meta = model_metadata(bare);
  meta["target_reference_fov_deg"] = "70";
  write_raw(path("bare.safetensors"), bare, meta);
  const std::string message = error_of([&] { load_model(path("bare.safetensors")); });
  EXPECT_NE(message.find("target_reference_fov_deg without the setup"), std::string::npos)
      << message;
}

TEST(ModelSetup, ValidateNamesTheFieldAndToStringSaysTheRange) {
  EXPECT_NO_THROW(ModelSetup{}.validate());
  EXPECT_THROW((ModelSetup{.gripper_max_width = 0.0}.validate()), ConfigError);
  const ModelSetup fixed;
  EXPECT_NE(fixed.to_string().find("camera FOV 70 deg"), std::string::npos) << fixed.to_string();
  const ModelSetup drawn{.camera_fov_deg_min = 60.0, .camera_fov_deg_max = 140.0};
  EXPECT_NE(drawn.to_string().find("camera FOV 60-140 deg"), std::string::npos)
      << drawn.to_string();
  EXPECT_NE(fixed, drawn);
  const ModelSetup per_camera{.camera_fov_deg_min = 60.0,
                              .camera_fov_deg_max = 140.0,
                              .target_reference_fov_deg = 70.0};
  EXPECT_NE(per_camera.to_string().find("per camera: at 70 deg"), std::string::npos)
      << per_camera.to_string();
  EXPECT_NE(per_camera, drawn);
  EXPECT_THROW((ModelSetup{.target_reference_fov_deg = 180.0}.validate()), ConfigError);
}

#ifdef SEEGRASP_CLI
// `seegrasp inspect` shows what the model was trained for, or that it does not say.
TEST_F(ModelFile, InspectPrintsTheSetup) {
  const auto inspect = [](const std::string& file, const char* extra) {
    const std::string command = std::string(SEEGRASP_CLI) + " inspect " + extra + " " + file + " 2>&1";
    std::string out;
    FILE* pipe = popen(command.c_str(), "r");
    char buffer[4096];
    while (pipe && fgets(buffer, sizeof buffer, pipe)) out += buffer;
    if (pipe) {
      EXPECT_EQ(pclose(pipe), 0) << out;
    }
    return out;
  };
  Model model = Model::random(small(), 3);
  model.label_normalization = LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  save_model(model, path("old.safetensors"));
  EXPECT_NE(inspect(path("old.safetensors").string(), "").find("setup        not recorded"),
            std::string::npos);
  model.setup = ModelSetup{.gripper_max_width = 0.08};
  save_model(model, path("m.safetensors"));
  const std::string text = inspect(path("m.safetensors").string(), "");
  EXPECT_NE(text.find("setup        gripper_max_width 0.08 m"), std::string::npos) << text;
  const std::string json = inspect(path("m.safetensors").string(), "--json -");
  EXPECT_NE(json.find("\"gripper_max_width_m\": 0.08"), std::string::npos) << json;
}
#endif

TEST(Model, RandomInitialisationIsPyTorchsUniformAndSeeded) {
  const Model a = Model::random(small(), 11), b = Model::random(small(), 11),
              c = Model::random(small(), 12);
  EXPECT_EQ(a.weights.tensors()[0].values, b.weights.tensors()[0].values);
  EXPECT_NE(a.weights.tensors()[0].values, c.weights.tensors()[0].values);
  // conv1 of an RGB model: fan_in 3 * 11 * 11, bound 1 / sqrt(363).
  const double bound = 1.0 / std::sqrt(363.0);
  double max_abs = 0;
  for (const float v : a.weights.conv_weight(0).values)
    max_abs = std::max(max_abs, double(std::abs(v)));
  EXPECT_LE(max_abs, bound);
  EXPECT_GT(max_abs, 0.95 * bound);
}

}  // namespace
}  // namespace seegrasp::nn
