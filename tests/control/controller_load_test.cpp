// Controller::load against real model files, made here with nn's API.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "fake_policy.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/safetensors.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::control {
namespace {

namespace fs = std::filesystem;

const nn::Architecture kTiny{.input_size = 64,
                             .pixel_format = nn::PixelFormat::Gray,
                             .width_multiplier = 0.0625,  // 4/64: shape inference recovers it
                             .head_hidden = {16},
                             .dropout = 0.0};

class ControllerLoad : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() / ("seegrasp_control_load_" + std::to_string(getpid()));
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }
  std::string path(const std::string& name) const { return (folder_ / name).string(); }

  static nn::Model model_with_labels() {
    nn::Model m = nn::Model::random(kTiny, 9);
    m.label_normalization = testing::test_normalization();
    m.setup = nn::ModelSetup{};
    m.setup->gripper_max_width = 0.08;
    return m;
  }

  // The message of the exception load() throws ("" if none).
  static std::string load_error(const std::string& file) {
    try {
      Controller::load(file);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }

  fs::path folder_;
};

TEST_F(ControllerLoad, LoadsAModelWrittenBySaveModel) {
  nn::save_model(model_with_labels(), path("good.safetensors"));
  Controller c = Controller::load(path("good.safetensors"));
  EXPECT_EQ(c.iconic_config().size, 64);
  EXPECT_EQ(c.iconic_config().channels, 1);
  EXPECT_EQ(c.policy().describe(), path("good.safetensors"));
  const Command cmd = c.tick(Observation::from_circle({320, 240}, 60, {640, 480}), 0.04);
  EXPECT_TRUE(cmd.camera_linear_velocity.allFinite());
  EXPECT_NE(cmd.status, Status::Fault) << cmd.reason;
}

TEST_F(ControllerLoad, RefusesAModelWithoutLabelNormalisationNamingTheFile) {
  nn::Model m = nn::Model::random(kTiny, 9);
  m.label_normalization.reset();
  nn::save_model(m, path("no_labels.safetensors"));
  const std::string error = load_error(path("no_labels.safetensors"));
  EXPECT_NE(error.find(path("no_labels.safetensors")), std::string::npos) << error;
  EXPECT_NE(error.find("label normalisation"), std::string::npos) << error;
  EXPECT_THROW(Controller::load(path("no_labels.safetensors")), FormatError);
}

TEST_F(ControllerLoad, RefusesAModelWithoutArchitectureMetadataNamingTheFile) {
  // What PyTorch's safetensors.torch.save_file writes: the tensors and no seegrasp metadata.
  const nn::Model m = model_with_labels();
  std::vector<nn::safetensors::TensorToWrite> tensors;
  for (const auto& t : m.weights.tensors()) {
    tensors.push_back(
        {t.name, std::vector<std::uint64_t>(t.shape.begin(), t.shape.end()), t.span()});
  }
  nn::safetensors::write(path("bare.safetensors"), tensors, {{"format", "pt"}});
  const std::string error = load_error(path("bare.safetensors"));
  EXPECT_NE(error.find(path("bare.safetensors")), std::string::npos) << error;
  EXPECT_NE(error.find("architecture"), std::string::npos) << error;
  EXPECT_THROW(Controller::load(path("bare.safetensors")), FormatError);
}

TEST_F(ControllerLoad, RefusesAMissingFileAndABadConfig) {
  EXPECT_THROW(Controller::load(path("absent.safetensors")), FileError);
  nn::save_model(model_with_labels(), path("good.safetensors"));
  EXPECT_THROW(Controller::load(path("good.safetensors"), ControllerConfig{.max_speed = -1}),
               ConfigError);
}

// With limits too wide to bind, the first command is the network's own output de-normalised
// with the model's label ranges: the controller feeds the network the right images (the fixed
// target, the current disc) and maps its outputs with the stored normalisation.
TEST_F(ControllerLoad, TheCommandIsTheNetworksOutputDenormalised) {
  nn::Model m = model_with_labels();
  m.label_normalization->action_min = {-0.3, -0.2, -0.1, 0.0};
  m.label_normalization->action_max = {0.3, 0.2, 0.1, 1.0};
  const ControllerConfig wide{.max_speed = 100,
                              .max_accel = 1e9,
                              .max_jerk = 1e12,
                              .stop_speed = 0.0,
                              .object_width = 0.02};
  Controller controller = Controller::from_model(m, wide, "in memory");
  const Observation current = Observation::from_circle({300, 260}, 45, {640, 480});
  const Command c = controller.tick(current, 0.04);

  nn::InferenceSession session(m, nn::InferenceOptions{.threads = 1});
  const cv::Mat target = vision::target_image(vision::IconicConfig{.size = 64});
  const cv::Mat image =
      vision::iconic_from_circle({{300, 260}, 45}, {640, 480}, vision::IconicConfig{.size = 64})
          .image;
  const auto view = [](const cv::Mat& i) {
    return nn::ImageView{i.data, i.rows, i.cols, 1, static_cast<std::ptrdiff_t>(i.step)};
  };
  session.set_target(view(target));
  const std::array<double, 4> expected =
      m.label_normalization->to_physical(session.predict(view(image)));
  EXPECT_EQ(c.status, Status::Approaching);
  EXPECT_NEAR(c.camera_linear_velocity.x(), expected[0], 1e-12);
  EXPECT_NEAR(c.camera_linear_velocity.y(), expected[1], 1e-12);
  EXPECT_NEAR(c.camera_linear_velocity.z(), expected[2], 1e-12);
  const double n = std::clamp(expected[3], 0.0, 1.0);
  // The width moves toward w_s + n (w_max - w_s) at max_width_speed from fully open.
  const double wanted = 0.02 + n * (0.08 - 0.02);
  EXPECT_NEAR(c.gripper_width, std::max(wanted, 0.08 - 0.1 * 0.04), 1e-12);
}

TEST_F(ControllerLoad, Bf16HeadGivesNearlyTheSameCommand) {
  const ControllerConfig wide{
      .max_speed = 100, .max_accel = 1e9, .max_jerk = 1e12, .stop_speed = 0.0};
  ControllerConfig bf16 = wide;
  bf16.head_precision = nn::HeadPrecision::Bf16;
  Controller f32_controller = Controller::from_model(model_with_labels(), wide);
  Controller bf16_controller = Controller::from_model(model_with_labels(), bf16);
  const Observation current = Observation::from_circle({300, 260}, 45, {640, 480});
  const Command a = f32_controller.tick(current, 0.04);
  const Command b = bf16_controller.tick(current, 0.04);
  EXPECT_LT((a.camera_linear_velocity - b.camera_linear_velocity).norm(), 0.01);  // m/s, of a +-0.5 range
}

// Warnings given while it lives (core/warning.hpp), instead of stderr.
class WarningCapture {
 public:
  WarningCapture() {
    previous_ = set_warning_handler([this](const std::string& m) { messages.push_back(m); });
  }
  ~WarningCapture() { set_warning_handler(previous_); }
  std::vector<std::string> messages;

 private:
  WarningHandler previous_;
};

// The command of the first tick on one detection, with limits too wide to bind.
Command first_command(Controller& controller) {
  return controller.tick(Observation::from_circle({300, 260}, 45, {640, 480}), 0.04);
}

const ControllerConfig kWide{
    .max_speed = 100, .max_accel = 1e9, .max_jerk = 1e12, .stop_speed = 0.0, .object_width = 0.02};

// What the network says for that detection against a target disc of `fraction`.
std::array<float, 4> network_output(const nn::Model& m, double fraction) {
  nn::InferenceSession session(m, nn::InferenceOptions{.threads = 1});
  const vision::IconicConfig input{.size = 64};
  const cv::Mat target = vision::target_image(input, {.radius_fraction = fraction});
  const cv::Mat image = vision::iconic_from_circle({{300, 260}, 45}, {640, 480}, input).image;
  const auto view = [](const cv::Mat& i) {
    return nn::ImageView{i.data, i.rows, i.cols, 1, static_cast<std::ptrdiff_t>(i.step)};
  };
  session.set_target(view(target));
  return session.predict(view(image));
}

TEST_F(ControllerLoad, TakesMaxWidthAndTheTargetDiscFromTheModel) {
  nn::Model m = model_with_labels();
  m.setup->gripper_max_width = 0.1;
  m.setup->target_radius_fraction = 0.3;
  nn::save_model(m, path("setup.safetensors"));
  WarningCapture warnings;
  Controller controller = Controller::load(path("setup.safetensors"), kWide);
  EXPECT_TRUE(warnings.messages.empty());
  EXPECT_TRUE(controller.setup_recorded());
  EXPECT_EQ(controller.setup(), *m.setup);
  EXPECT_EQ(controller.config().max_width, 0.1);

  const Command c = first_command(controller);
  const auto with_models_disc = m.label_normalization->to_physical(network_output(m, 0.3));
  const auto with_default_disc =
      m.label_normalization->to_physical(network_output(m, vision::TargetImageConfig{}.radius_fraction));
  EXPECT_NEAR(c.camera_linear_velocity.x(), with_models_disc[0], 1e-12);
  EXPECT_NEAR(c.camera_linear_velocity.z(), with_models_disc[2], 1e-12);
  // The test would not tell the discs apart if the network ignored the target.
  EXPECT_GT(std::abs(with_models_disc[2] - with_default_disc[2]), 1e-6);
  // The opening starts at the model's 0.1 m, not at a default.
  EXPECT_NEAR(c.gripper_width, std::max(0.02 + std::clamp(with_models_disc[3], 0.0, 1.0) * 0.08,
                                        0.1 - 0.1 * 0.04),
              1e-12);
}

// A model trained with per-camera targets drives toward the disc of the camera it is told of
// (ControllerConfig::camera_fov_deg), the middle of its FOV range when told nothing.
TEST_F(ControllerLoad, APerCameraTargetModelUsesTheConfiguredCamerasDisc) {
  nn::Model m = model_with_labels();
  m.setup->camera_fov_deg_min = 60.0;
  m.setup->camera_fov_deg_max = 140.0;
  m.setup->target_radius_fraction = 0.25;
  m.setup->target_reference_fov_deg = 70.0;
  nn::save_model(m, path("per_camera.safetensors"));
  const auto command_at = [&](std::optional<double> fov) {
    ControllerConfig config = kWide;
    config.camera_fov_deg = fov;
    Controller controller = Controller::load(path("per_camera.safetensors"), config);
    return first_command(controller);
  };
  const auto expect_disc = [&](const Command& c, double fov) {
    const double fraction = vision::target_for_camera({.radius_fraction = 0.25}, 70.0, fov).radius_fraction;
    const auto expected = m.label_normalization->to_physical(network_output(m, fraction));
    EXPECT_NEAR(c.camera_linear_velocity.z(), expected[2], 1e-12) << "fov " << fov;
  };
  expect_disc(command_at(135.0), 135.0);
  expect_disc(command_at(70.0), 70.0);
  expect_disc(command_at(std::nullopt), 100.0);  // the middle of 60-140
  {
    ControllerConfig config = kWide;
    config.camera_fov_deg = 135.0;
    const Controller controller = Controller::load(path("per_camera.safetensors"), config);
    const cv::Mat own = vision::target_image(
        controller.iconic_config(), vision::target_for_camera({.radius_fraction = 0.25}, 70.0, 135.0));
    EXPECT_EQ(cv::norm(controller.target_image(), own, cv::NORM_INF), 0.0);
  }
  EXPECT_NE(command_at(135.0).camera_linear_velocity.z(), command_at(70.0).camera_linear_velocity.z());
  // A fixed-target model ignores the camera.
  m.setup->target_reference_fov_deg = 0.0;
  nn::save_model(m, path("fixed.safetensors"));
  ControllerConfig config = kWide;
  config.camera_fov_deg = 135.0;
  Controller fixed = Controller::load(path("fixed.safetensors"), config);
  const auto trained = m.label_normalization->to_physical(network_output(m, 0.25));
  EXPECT_NEAR(first_command(fixed).camera_linear_velocity.z(), trained[2], 1e-12);
  // A FOV whose disc would not fit the image, and one outside (0, 180).
  config.camera_fov_deg = 20.0;
  EXPECT_THROW(Controller::load(path("per_camera.safetensors"), config), ConfigError);
  config.camera_fov_deg = 190.0;
  EXPECT_THROW(config.validate(), ConfigError);
}

TEST_F(ControllerLoad, RefusesAConfigThatContradictsTheModelNamingBothValues) {
  nn::Model m = model_with_labels();
  m.setup->gripper_max_width = 0.1;
  nn::save_model(m, path("setup.safetensors"));
  try {
    Controller::load(path("setup.safetensors"), ControllerConfig{.max_width = 0.08});
    ADD_FAILURE() << "accepted max_width 0.08 for a model trained for 0.1";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("max_width = 0.08"), std::string::npos) << what;
    EXPECT_NE(what.find("gripper_max_width = 0.1 m"), std::string::npos) << what;
    EXPECT_NE(what.find(path("setup.safetensors")), std::string::npos) << what;
  }
  EXPECT_EQ(Controller::load(path("setup.safetensors"), ControllerConfig{.max_width = 0.1})
                .config()
                .max_width,
            0.1);
}

TEST_F(ControllerLoad, RefusesAnObjectWiderThanTheModelsGripper) {
  nn::save_model(model_with_labels(), path("setup.safetensors"));  // 0.08 m
  try {
    Controller::load(path("setup.safetensors"), ControllerConfig{.object_width = 0.09});
    ADD_FAILURE() << "accepted a 0.09 m object for a 0.08 m gripper";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("object_width = 0.09"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0.08"), std::string::npos) << e.what();
  }
}

TEST_F(ControllerLoad, LoadsAnOlderFileWithAWarningAndTheDocumentedDefaults) {
  nn::Model m = model_with_labels();
  m.setup.reset();  // as every file written before models carried their setup
  nn::save_model(m, path("old.safetensors"));
  {
    WarningCapture warnings;
    Controller controller = Controller::load(path("old.safetensors"), kWide);
    ASSERT_EQ(warnings.messages.size(), 1u);
    const std::string& w = warnings.messages[0];
    EXPECT_NE(w.find(path("old.safetensors")), std::string::npos) << w;
    EXPECT_NE(w.find("gripper_max_width = 0.1 m"), std::string::npos) << w;
    EXPECT_NE(w.find("docs/model_format.md"), std::string::npos) << w;
    EXPECT_FALSE(controller.setup_recorded());
    EXPECT_EQ(controller.setup(), nn::ModelSetup{});
    EXPECT_EQ(controller.config().max_width, 0.10);
    const auto expected = m.label_normalization->to_physical(
        network_output(m, vision::TargetImageConfig{}.radius_fraction));
    EXPECT_NEAR(first_command(controller).camera_linear_velocity.z(), expected[2], 1e-12);
  }
  {
    // The integrator who knows the opening says so; the warning still tells what was assumed.
    WarningCapture warnings;
    ControllerConfig given = kWide;
    given.max_width = 0.08;
    Controller controller = Controller::load(path("old.safetensors"), given);
    ASSERT_EQ(warnings.messages.size(), 1u);
    EXPECT_NE(warnings.messages[0].find("using ControllerConfig.max_width = 0.08 m"),
              std::string::npos)
        << warnings.messages[0];
    EXPECT_EQ(controller.config().max_width, 0.08);
    EXPECT_EQ(controller.setup().gripper_max_width, 0.08);
  }
}

TEST_F(ControllerLoad, ControllersShareOneModelInMemory) {
  const auto model = std::make_shared<const nn::Model>(model_with_labels());
  Controller a = Controller::from_model(model, kWide, "shared");
  Controller b = Controller::from_model(model, ControllerConfig{.object_width = 0.06}, "shared");
  EXPECT_EQ(model.use_count(), 3);
  const Command ca = first_command(a);
  Controller c = Controller::from_model(model, kWide, "shared");
  EXPECT_EQ(first_command(c).camera_linear_velocity, ca.camera_linear_velocity);
  EXPECT_EQ(b.config().object_width, 0.06);
}

}  // namespace
}  // namespace seegrasp::control
