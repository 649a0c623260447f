// The learner mixed with the expert: beta 0 is the network, beta 1 the expert's label, in
// between one coin per call; both outputs are kept for the recorder.
#include <gtest/gtest.h>

#include "seegrasp/core/error.hpp"
#include "seegrasp/dagger/dagger_config.hpp"
#include "seegrasp/dagger/mixture_policy.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::dagger {
namespace {

std::shared_ptr<const nn::Model> small_model() {
  nn::Model m = nn::Model::random(nn::Architecture{.input_size = 64,
                                                   .pixel_format = nn::PixelFormat::Gray,
                                                   .width_multiplier = 0.125,
                                                   .head_hidden = {16},
                                                   .dropout = 0.0},
                                  11);
  m.label_normalization = nn::LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  return std::make_shared<const nn::Model>(std::move(m));
}

cv::Mat disc(double cx, double cy, double r) {
  cv::Mat m(64, 64, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) < r) m.at<std::uint8_t>(y, x) = 255;
    }
  }
  return m;
}

struct Fixture {
  std::shared_ptr<const nn::Model> model = small_model();
  eval::GroundTruth truth{
      .camera_p_goal = {0.02, -0.01, 0.15}, .ball_radius = 0.03, .camera_v_ball = {0.01, 0.0, 0.0}};
  cv::Mat target, current = disc(40, 30, 9);
  Fixture() {
    vision::render_target_image({.size = 64, .channels = 1}, vision::TargetImageConfig{}, target);
  }
  MixturePolicy make(double beta, std::uint64_t seed = 1) {
    MixtureConfig config;
    config.beta = beta;
    MixturePolicy p(model, config, &truth, Rng(seed));
    p.set_target(target);
    return p;
  }
};

TEST(MixturePolicy, BetaZeroIsTheLearnerAndBetaOneTheExpert) {
  Fixture f;
  nn::InferenceSession session(*f.model, {.threads = 1});
  session.set_target({f.target.data, 64, 64, 1, 64});
  const nn::RawOutput network = session.predict({f.current.data, 64, 64, 1, 64});

  MixturePolicy learner = f.make(0.0);
  const std::array<float, 4> out = learner.predict(f.current);
  EXPECT_EQ(out, network);
  EXPECT_FALSE(learner.last_call().expert_acted);
  EXPECT_EQ(learner.last_call().network, network);

  MixturePolicy expert = f.make(1.0);
  const std::array<float, 4> e = expert.predict(f.current);
  const expert::ExpertLabel label = expert::expert_label(expert::ExpertFieldConfig{}, 0.5,
                                                         {.camera_p_goal = f.truth.camera_p_goal,
                                                          .object_radius = f.truth.ball_radius,
                                                          .camera_v_object = f.truth.camera_v_ball},
                                                         true);
  EXPECT_EQ(e, label.normalized);
  EXPECT_TRUE(expert.last_call().expert_acted);
  EXPECT_EQ(expert.last_call().label.normalized, label.normalized);
  // The learner's output is computed (for the recorder) even when the expert acts.
  EXPECT_EQ(expert.last_call().network, network);
  EXPECT_NE(label.normalized, network);
  // The image the network saw is kept.
  EXPECT_EQ(cv::norm(expert.last_image(), f.current, cv::NORM_INF), 0.0);
  EXPECT_EQ(expert.last_call().calls, 1u);
}

// A model with a yaw output: the label is the turning expert's (open hand, the yaw rate of the
// grasp axis), and whoever acts gives the yaw too.
TEST(MixturePolicy, AModelThatTurnsTheHandGetsTheTurningExpertsLabelAndYaw) {
  Fixture f;
  nn::Model m = *f.model;
  m.architecture.yaw_output = true;
  m = nn::Model::random(m.architecture, 11);
  m.label_normalization = f.model->label_normalization;
  m.label_normalization->yaw_rate_limit = 0.8;
  auto model = std::make_shared<const nn::Model>(std::move(m));
  f.truth.grasp_axis_angle = 0.5;  // well off the axis: the hand opens fully
  f.truth.camera_p_goal = {0.01, 0.0, 0.03};  // inside the hold: the approach waits
  nn::InferenceSession session(*model, {.threads = 1});
  session.set_target({f.target.data, 64, 64, 1, 64});
  session.predict({f.current.data, 64, 64, 1, 64});
  const double network_yaw = model->label_normalization->yaw_to_physical(
      session.last_outputs()[nn::kYawOutput]);

  MixtureConfig config;
  config.beta = 1.0;
  MixturePolicy expert(model, config, &f.truth, Rng(1));
  expert.set_target(f.target);
  ASSERT_TRUE(expert.turns_hand());
  // It draws the image the model was trained on: a model without a setup the disc, a turning
  // model's setup the ellipse (drawn as a disc the network cannot see the grasp axis).
  EXPECT_EQ(expert.input().shape, vision::IconicShape::Disc);
  {
    nn::Model with_setup = *model;
    with_setup.setup = nn::ModelSetup{};
    with_setup.setup->iconic_shape = vision::IconicShape::Ellipse;
    with_setup.setup->min_elongation = 1.3;
    const MixturePolicy p(std::make_shared<const nn::Model>(with_setup), config, &f.truth, Rng(1));
    EXPECT_EQ(p.input().shape, vision::IconicShape::Ellipse);
    EXPECT_EQ(p.input().min_elongation, 1.3);
  }
  const control::PolicyOutput e = expert.act(f.current);
  const double rate = expert::expert_yaw_rate(0.5, config.hand_turn);
  EXPECT_NEAR(e.yaw_rate, rate, 1e-12);
  EXPECT_NEAR(expert.last_call().label_yaw_rate, rate, 1e-12);
  EXPECT_NEAR(expert.last_call().network_yaw_rate, network_yaw, 1e-6);
  EXPECT_EQ(e.raw[3], 1.0f) << "off the axis the turning expert keeps the hand open";
  EXPECT_EQ(expert.last_call().label.width_fraction, 1.0);
  const expert::ExpertLabel plain = expert::expert_label(
      expert::ExpertFieldConfig{}, 0.5,
      {.camera_p_goal = f.truth.camera_p_goal,
       .object_radius = f.truth.ball_radius,
       .camera_v_object = f.truth.camera_v_ball},
      true);
  EXPECT_LT(plain.width_fraction, 1.0) << "the plain expert would be closing here";
  EXPECT_GT(plain.velocity.z(), 0.0);
  EXPECT_LT(expert.last_call().label.velocity.z(), 0.75 * plain.velocity.z())
      << "off the axis, inside the hold, the approach waits";

  config.beta = 0.0;
  MixturePolicy learner(model, config, &f.truth, Rng(1));
  learner.set_target(f.target);
  EXPECT_NEAR(learner.act(f.current).yaw_rate, network_yaw, 1e-6);
  EXPECT_NEAR(learner.last_call().label_yaw_rate, rate, 1e-12) << "labelled whoever acts";

  // A model without yaw: no rotation, whatever the angle.
  MixturePolicy flat = f.make(1.0);
  EXPECT_FALSE(flat.turns_hand());
  EXPECT_EQ(flat.act(f.current).yaw_rate, 0.0);
}

TEST(MixturePolicy, LetsTheExpertActOnAboutBetaOfTheTicksFromItsOwnStream) {
  Fixture f;
  MixturePolicy a = f.make(0.3, 7), b = f.make(0.3, 7);
  int acted = 0;
  constexpr int kCalls = 600;
  for (int i = 0; i < kCalls; ++i) {
    a.predict(f.current);
    b.predict(f.current);
    EXPECT_EQ(a.last_call().expert_acted, b.last_call().expert_acted);
    acted += a.last_call().expert_acted;
  }
  // Binomial(600, 0.3): mean 180, sd 11.2; five sd either side.
  EXPECT_GT(acted, 124);
  EXPECT_LT(acted, 236);
  EXPECT_EQ(a.last_call().calls, std::uint64_t{kCalls});
}

TEST(MixturePolicy, RefusesWhatItCannotRun) {
  Fixture f;
  MixtureConfig bad;
  bad.beta = 1.5;
  EXPECT_THROW(MixturePolicy(f.model, bad, &f.truth, Rng(1)), ConfigError);
  EXPECT_THROW(MixturePolicy(f.model, MixtureConfig{}, nullptr, Rng(1)), ConfigError);
  nn::Model bare = *f.model;
  bare.label_normalization.reset();
  EXPECT_THROW(
      MixturePolicy(std::make_shared<const nn::Model>(bare), MixtureConfig{}, &f.truth, Rng(1)),
      ConfigError);
}

TEST(ScenarioSpec, ReadsAndWritesEveryForm) {
  for (const char* text :
       {"static", "side", "precision", "dynamic:0.05", "dynamic:0.0125", "fov:135"}) {
    EXPECT_EQ(parse_scenario_spec(text, "--rollouts").name(), text);
  }
  const ScenarioSpec d = parse_scenario_spec("dynamic:0.08", "--rollouts");
  const eval::EvalConfig c = d.apply(eval::EvalConfig{});
  EXPECT_EQ(c.scenario, eval::Scenario::Dynamic);
  EXPECT_DOUBLE_EQ(c.target_speed, 0.08);
  EXPECT_EQ(c.approach_time_s(), 10.0);  // seegrasp eval's default for a moving ball
  EXPECT_EQ(parse_scenario_spec("precision", "x").apply(eval::EvalConfig{}).approach_time_s(),
            12.0);
  // The one rule: a moving ball under the precision protocol waits for standstill too.
  EXPECT_EQ(eval::default_max_time_s(eval::Scenario::Dynamic, true), 12.0);
  // Speeds written in mm/s, as before version 1, are refused with the m/s spelling named.
  try {
    parse_scenario_spec("dynamic:50", "--rollouts");
    ADD_FAILURE() << "50 m/s accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dynamic:0.05 for 50 mm/s"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(parse_scenario_spec("fov:135", "x").apply(eval::EvalConfig{}, 3.0).fov_deg, 135.0);
  EXPECT_EQ(scenario_list_name(parse_scenario_list("static,fov:100", "x")), "static,fov:100");
}

TEST(ScenarioSpec, RefusesBadFormsNamingTheOption) {
  for (const char* text : {"", "dynamic", "dynamic:", "dynamic:-3", "dynamic:fast", "fov:190",
                           "tilt:30", "static,static"}) {
    try {
      parse_scenario_list(text, "--rollouts");
      FAIL() << "accepted \"" << text << "\"";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("--rollouts"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace seegrasp::dagger
