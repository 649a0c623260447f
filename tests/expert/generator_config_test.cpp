#include "seegrasp/expert/generator_config.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp::expert {
namespace {

// Expects validate() to throw a ConfigError whose message names `field`.
void expect_rejected(const std::function<void(GeneratorConfig&)>& edit, const std::string& field) {
  GeneratorConfig c;
  edit(c);
  try {
    c.validate();
    ADD_FAILURE() << "accepted a config with a bad " << field;
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(GeneratorConfig, DefaultsAreValidAndCoverTheFieldsSpeed) {
  const GeneratorConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_GE(c.velocity_limit, c.field.max_speed);
  EXPECT_EQ(c.mode, ExpertMode::Consistent);
  EXPECT_EQ(c.object.radius_min, 0.025);
  EXPECT_EQ(c.object.radius_max, 0.035);
  EXPECT_EQ(c.gripper_max_width, 0.08);  // the Franka Hand
  const auto lo = c.action_min(), hi = c.action_max();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(lo[i], -0.5);
    EXPECT_EQ(hi[i], 0.5);
  }
  EXPECT_EQ(lo[3], 0.0);  // the width label is the normalised opening itself
  EXPECT_EQ(hi[3], 1.0);
}

TEST(GeneratorConfig, RejectsContradictoryFieldsByName) {
  expect_rejected([](auto& c) { c.object.radius_min = 0.05, c.object.radius_max = 0.02; },
                  "radius_max");
  expect_rejected([](auto& c) { c.object.radius_min = 0.0; }, "radius_min");
  expect_rejected([](auto& c) { c.image.channels = 2; }, "channels");
  expect_rejected([](auto& c) { c.image.size = 4; }, "size");
  expect_rejected([](auto& c) { c.world.camera.fov_deg = 180; }, "fov_deg");
  expect_rejected([](auto& c) { c.velocity_limit = 0.3; }, "velocity_limit");
  // The widest object must fit the hand with the margin: refused, never clamped.
  expect_rejected([](auto& c) { c.gripper_max_width = 0.075; }, "gripper_max_width");
  expect_rejected([](auto& c) { c.object.radius_max = 0.04; }, "gripper_max_width");
  expect_rejected([](auto& c) { c.object.shapes.clear(); }, "shapes");
  expect_rejected([](auto& c) { c.rings.radii.clear(); }, "radii");
  expect_rejected([](auto& c) { c.rings.radii = {0.1, -0.01}; }, "radii[1]");
  expect_rejected([](auto& c) { c.rings.height_min = 0.3, c.rings.height_max = 0.2; },
                  "height_max");
  expect_rejected([](auto& c) { c.rings.angles = 0; }, "angles");
  expect_rejected([](auto& c) { c.object.position_max.x() = 0.1; }, "position_max.x");
  expect_rejected([](auto& c) { c.approach_axis = Eigen::Vector3d::Zero(); }, "approach_axis");
  expect_rejected([](auto& c) { c.image_down_hint = Eigen::Vector3d(0, 0, 2); }, "image_down_hint");
  expect_rejected([](auto& c) { c.field.final_gain = 80; }, "final_gain");
  expect_rejected([](auto& c) { c.noise.box_probability = -0.1; }, "box_probability");
  expect_rejected([](auto& c) { c.max_ticks = 2; }, "max_ticks");
  expect_rejected([](auto& c) { c.goal_tolerance = 0; }, "goal_tolerance");
  expect_rejected([](auto& c) { c.paper_literal_duration = 0; }, "paper_literal_duration");
  expect_rejected([](auto& c) { c.fov_range_deg = {10, 90}; }, "fov_range_deg[0]");
  expect_rejected([](auto& c) { c.fov_range_deg = {90, 60}; }, "fov_range_deg[1]");
}

TEST(GeneratorConfig, NamesTheNestedStructInMessages) {
  GeneratorConfig c;
  c.world.camera.fov_deg = -1;
  try {
    c.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("GeneratorConfig.world"), std::string::npos) << e.what();
  }
}

TEST(GeneratorConfig, ModesHaveStableNames) {
  EXPECT_EQ(expert_mode_name(ExpertMode::Consistent), "consistent");
  EXPECT_EQ(expert_mode_name(ExpertMode::PaperLiteral), "paper-literal");
  EXPECT_EQ(parse_expert_mode("paper-literal", "--mode"), ExpertMode::PaperLiteral);
  EXPECT_EQ(parse_expert_mode("consistent", "--mode"), ExpertMode::Consistent);
  EXPECT_THROW(parse_expert_mode("literal", "--mode"), ConfigError);
}

TEST(GeneratorConfig, JsonHoldsTheWholeConfigAndTheSeedDeterministically) {
  GeneratorConfig c;
  c.world.camera.fov_deg = 60;
  c.rings.radii = {0.05, 0.12};
  c.mode = ExpertMode::PaperLiteral;
  const std::string text = to_json(c, 1234);
  EXPECT_EQ(text, to_json(c, 1234));
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["seed"], 1234);
  EXPECT_EQ(j["mode"], "paper-literal");
  EXPECT_EQ(j["world"]["camera"]["fov_deg"], 60.0);
  EXPECT_EQ(j["rings"]["radii_m"], nlohmann::json({0.05, 0.12}));
  EXPECT_EQ(j["image"]["size_px"], 224);
  EXPECT_EQ(j["labels"]["action_min"], nlohmann::json({-0.5, -0.5, -0.5, 0.0}));
  EXPECT_EQ(j["object"]["radius_max_m"], 0.035);
  EXPECT_EQ(j["object"]["shapes"], nlohmann::json({"sphere"}));
  EXPECT_EQ(j["gripper_max_width_m"], 0.08);
  EXPECT_EQ(j["field"]["final_gain_1_s"], c.field.final_gain);
  EXPECT_EQ(j["world"]["gravity_compensation"], true);
  EXPECT_NE(to_json(c, 1235), text);
  // A fixed FOV has no range; a drawn one is recorded where the trainer reads the model's setup.
  EXPECT_FALSE(j.contains("fov_range_deg"));
  c.fov_range_deg = {60, 140};
  EXPECT_EQ(nlohmann::json::parse(to_json(c, 1234))["fov_range_deg"], nlohmann::json({60.0, 140.0}));
  EXPECT_FALSE(nlohmann::json::parse(to_json(c, 1234)).contains("per_camera_target"));
  c.per_camera_target = true;
  EXPECT_EQ(nlohmann::json::parse(to_json(c, 1234))["per_camera_target"], true);
}

}  // namespace
}  // namespace seegrasp::expert
