// DAgger end to end on a tiny scale: one round (rollouts of a random learner mixed with the
// expert -> the expert's labels -> the aggregate dataset -> training -> held-out evaluation),
// the appended labels checked against the expert field recomputed from the stored states, the
// rollouts checked against evaluation's own episodes, and a round killed after each phase (and
// in the middle of training) resumed to the same files as an uninterrupted run.
#include "seegrasp/dagger/dagger_run.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "dagger_fixture.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dagger/aggregate_dataset.hpp"
#include "seegrasp/dagger/rollouts.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/expert/expert_label.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/sim/camera.hpp"

namespace seegrasp::dagger {
namespace {

namespace fs = std::filesystem;
using testing::bytes_of;
using testing::TempDir;

struct Files {
  fs::path dataset, model;
};

Files small_inputs(const TempDir& dir) {
  Files f{dir / "d0.h5", dir / "start.safetensors"};
  testing::write_small_dataset(f.dataset);
  testing::write_small_model(f.model, f.dataset);
  return f;
}

DaggerHooks quiet() {
  DaggerHooks h;
  h.progress = nullptr;
  h.message = [](const std::string&) {};
  return h;
}

Eigen::Isometry3d pose_of(const std::vector<double>& rows, std::size_t n) {
  const double* p = rows.data() + 7 * n;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return t;
}

TEST(DaggerRound, OneTinyRoundAppendsTheExpertsLabelsOfTheLearnersStatesAndRetrains) {
  TempDir dir("round");
  const Files in = small_inputs(dir);
  DaggerConfig config = testing::small_config(in.model, in.dataset, dir / "run");
  const DaggerSummary s = DaggerRun(config, quiet()).run();
  ASSERT_EQ(s.rows.size(), 2u);
  EXPECT_FALSE(s.stopped);
  const fs::path run = dir / "run";
  for (const char* f : {"config.json", "rounds.csv", "success_vs_round.png", "success_vs_round.csv",
                        "round_0/eval/static.json", "round_1/rollouts.json", "round_1/dataset.h5",
                        "round_1/trained.json", "round_1/train/model.safetensors",
                        "round_1/eval/static.json", "round_1/round.json"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }

  const dataset::Reader before(in.dataset);
  const dataset::Reader after(run / "round_1/dataset.h5");
  const std::size_t n0 = before.demos().size();
  ASSERT_GT(after.demos().size(), n0);
  const RoundRow& row = s.rows[1];
  EXPECT_EQ(row.demos_added, static_cast<int>(after.demos().size() - n0));
  EXPECT_EQ(row.pairs_total, after.total_samples());
  EXPECT_EQ(row.pairs_added, after.total_samples() - before.total_samples());
  EXPECT_EQ(row.beta, 0.5);
  EXPECT_GT(row.expert_share, 0.0);
  EXPECT_LT(row.expert_share, 1.0);
  EXPECT_GT(row.learner_loss, 0.0);
  EXPECT_TRUE(std::isfinite(row.valid_loss));
  EXPECT_TRUE(std::isfinite(row.valid_loss_initial_split));
  ASSERT_EQ(row.success.size(), 1u);
  EXPECT_GE(row.success[0], 0.0);
  // The starting demos are there unchanged, with their split.
  for (std::uint32_t i = 0; i < n0; ++i) {
    const auto a = before.actions(i), b = after.actions(i);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "demo " << i;
  }
  for (std::uint32_t v : before.split("valid")) {
    const auto& valid = after.split("valid");
    EXPECT_NE(std::find(valid.begin(), valid.end(), v), valid.end()) << "demo " << v;
  }
  const std::vector<std::string> rounds = recorded_rounds(after.env_args(), after.name());
  ASSERT_EQ(rounds.size(), 1u);
  EXPECT_EQ(nlohmann::json::parse(rounds[0])["first_demo"], n0);

  // Every appended label is the expert's at the stored state: camera pose, ball position and the
  // ball's velocity (a line at constant speed: its displacement over the demo's time).
  const expert::ExpertFieldConfig field;
  const vision::TargetImageConfig target;
  int moving = 0, feed_forward_visible = 0;
  std::uint64_t checked = 0;
  for (std::size_t d = n0; d < after.demos().size(); ++d) {
    const auto demo = static_cast<std::uint32_t>(d);
    const dataset::DemoInfo& info = after.demo(demo);
    const dataset::DemoStates st = after.read_states(demo);
    const auto labels = after.actions(demo);
    const std::size_t n = info.num_samples;
    EXPECT_LE(n, 12u) << "demo " << d << " was not thinned to max_samples_per_episode";
    Eigen::Vector3d base_v_ball = Eigen::Vector3d::Zero();
    const Eigen::Vector3d p0(st.ball_position[0], st.ball_position[1], st.ball_position[2]);
    const Eigen::Vector3d p1(st.ball_position[3 * (n - 1)], st.ball_position[3 * (n - 1) + 1],
                             st.ball_position[3 * (n - 1) + 2]);
    if (n >= 2 && (p1 - p0).norm() > 1e-9) {
      base_v_ball = (p1 - p0) / (st.time[n - 1] - st.time[0]);
      ++moving;
      EXPECT_NEAR(base_v_ball.norm(), 0.040, 1e-6) << "demo " << d;
    }
    const double radius = info.ball_radius;
    const double reach = sim::grasp_distance(radius, 70.0, target);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Isometry3d base_T_camera = pose_of(st.camera_pose, k);
      const Eigen::Vector3d base_p_ball(st.ball_position[3 * k], st.ball_position[3 * k + 1],
                                        st.ball_position[3 * k + 2]);
      const Eigen::Vector3d camera_p_goal =
          base_T_camera.inverse() * base_p_ball - reach * Eigen::Vector3d::UnitZ();
      const expert::LabelState state{
          .camera_p_goal = camera_p_goal,
          .object_radius = radius,
          .camera_v_object = base_T_camera.linear().transpose() * base_v_ball};
      const expert::ExpertLabel want = expert::expert_label(field, 0.5, state, true);
      for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_NEAR(labels[4 * k + i], want.normalized[i], 2e-6)
            << "demo " << d << " sample " << k << " output " << i;
      }
      // The width in metres at the generator's fully open hand (the dataset's w_max).
      const double max_width = expert::GeneratorConfig{}.gripper_max_width;
      EXPECT_NEAR(st.command[4 * k + 3],
                  2 * radius + want.width_fraction * (max_width - 2 * radius), 1e-9);
      const expert::ExpertLabel field_only = expert::expert_label(field, 0.5, state, false);
      if (std::abs(field_only.normalized[0] - want.normalized[0]) +
              std::abs(field_only.normalized[1] - want.normalized[1]) >
          0.01) {
        ++feed_forward_visible;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, row.pairs_added);
  EXPECT_GT(moving, 0) << "no rollout of the moving ball was recorded";
  EXPECT_GT(feed_forward_visible, 0) << "the moving ball's velocity is not in any label";

  // Training ran from the starting weights and changed them.
  EXPECT_NE(bytes_of(run / "round_1/train/model.safetensors"), bytes_of(in.model));
  const std::string csv = bytes_of(run / "rounds.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;
  EXPECT_EQ(csv.rfind("round,beta,episodes,demos_added,pairs_added,pairs_total", 0), 0u) << csv;
}

TEST(DaggerRollouts, TheLearnerAloneRunsEvaluationsOwnEpisodes) {
  TempDir dir("rollouts");
  const Files in = small_inputs(dir);
  RolloutRequest request;
  request.model = std::make_shared<const nn::Model>(nn::load_model(in.model));
  request.model_path = in.model;
  request.mixture.beta = 0.0;
  request.scenarios = parse_scenario_list("static,dynamic:0.04", "test");
  request.episodes = 4;
  request.stream = 17;
  request.max_time_s = 1.0;
  request.episode.threads = 2;
  std::vector<std::size_t> samples;
  const RolloutSummary s =
      roll_out(request, [&](dataset::Demo&& d) { samples.push_back(d.num_samples); });
  ASSERT_EQ(s.scenarios.size(), 2u);
  EXPECT_EQ(s.expert_ticks, 0u);
  for (std::size_t j = 0; j < 2; ++j) {
    eval::EvalConfig c = request.scenarios[j].apply(request.episode, request.max_time_s);
    c.controller = eval::ControllerKind::Policy;
    c.model = in.model;
    c.episodes = 2;
    c.seed = rollout_eval_seed(request.stream, j, request.held_out_seed);
    EXPECT_EQ(c.seed, s.scenarios[j].eval_seed);
    const eval::Evaluation e = eval::evaluate(c);
    const eval::Aggregate& a = s.scenarios[j].aggregate;
    EXPECT_EQ(a.successes, e.aggregate.successes);
    EXPECT_EQ(a.outcomes, e.aggregate.outcomes);
    EXPECT_EQ(a.final_error_mm_mean, e.aggregate.final_error_mm_mean) << "scenario " << j;
    EXPECT_EQ(a.path_length_m_mean, e.aggregate.path_length_m_mean) << "scenario " << j;
  }
  EXPECT_NE(rollout_eval_seed(17, 0, 1), 1u);
  EXPECT_NE(rollout_eval_seed(17, 0, 1), rollout_eval_seed(17, 1, 1));
}

TEST(DaggerRound, OnOneBracketEachRolloutRecordsItsSizeClassesTarget) {
  // On one camera bracket every demonstration's target is its object's size-class disc; a
  // rollout must record the disc its controller was given, which is one of those, never the
  // default disc of the adjustable mount.
  TempDir dir("bracket");
  const fs::path data = dir / "d0.h5", model = dir / "start.safetensors";
  expert::GeneratorConfig g = testing::small_generator();
  g.bracket_reach = expert::GeneratorConfig::kCellBracket;
  g.size_classes = 2;
  expert::GenerationOptions options;
  options.pairs = 150;
  options.threads = 1;
  options.valid_fraction = 0.25;
  expert::generate_dataset(data, g, options);
  testing::write_small_model(model, data);
  {
    nn::Model m = nn::load_model(model);
    m.setup->bracket_reach = g.bracket_reach;
    m.setup->size_classes = g.size_classes;
    m.setup->size_min = g.object.radius_min;
    m.setup->size_max = g.object.radius_max;
    nn::save_model(m, model);
  }
  const dataset::Reader before(data);
  const std::size_t bytes = before.image_format().bytes();
  auto target_of = [&](const dataset::Reader& r, std::uint32_t demo) {
    std::vector<std::uint8_t> t(bytes);
    r.read_target_image(demo, t);
    return t;
  };
  std::set<std::vector<std::uint8_t>> class_targets;
  for (const dataset::DemoInfo& d : before.demos()) class_targets.insert(target_of(before, d.demo));
  ASSERT_GE(class_targets.size(), 2u) << "the dataset should hold both classes' discs";

  DaggerConfig config = testing::small_config(model, data, dir / "run");
  config.episodes_per_round = 6;
  config.rollouts = parse_scenario_list("static", "test");
  DaggerRun(config, quiet()).run();
  const dataset::Reader after(dir / "run/round_1/dataset.h5");
  ASSERT_GT(after.demos().size(), before.demos().size());
  for (std::size_t i = before.demos().size(); i < after.demos().size(); ++i) {
    EXPECT_EQ(class_targets.count(target_of(after, after.demos()[i].demo)), 1u)
        << "rollout demo " << i << "'s target is none of the size classes' discs";
  }
}

// rounds.csv without its wall-time columns (the last three).
std::string without_times(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) {
    for (int i = 0; i < 3; ++i) line.erase(line.rfind(','));
    out += line + "\n";
  }
  return out;
}

struct Killed {};

TEST(DaggerResume, ARoundKilledAfterAnyPhaseOrInTrainingEndsWithTheUninterruptedFiles) {
  TempDir dir("resume");
  const Files in = small_inputs(dir);
  const fs::path run = dir / "run";
  DaggerConfig config = testing::small_config(in.model, in.dataset, run);
  config.checkpoint_every_steps = 2;
  DaggerRun(config, quiet()).run();
  const std::vector<std::string> compared = {
      "round_1/dataset.h5", "round_1/train/model.safetensors", "round_1/train/last.safetensors",
      "round_1/eval/static.json", "round_1/rollouts.json"};
  std::map<std::string, std::string> want;
  for (const std::string& f : compared) want[f] = bytes_of(run / f);
  const std::string want_rows = without_times(bytes_of(run / "rounds.csv"));
  // rollouts.json carries its wall time: compare it without.
  auto rollouts_without_time = [](const std::string& text) {
    nlohmann::json j = nlohmann::json::parse(text);
    j.erase("rollout_s");
    return j.dump();
  };
  want["round_1/rollouts.json"] = rollouts_without_time(want["round_1/rollouts.json"]);

  struct Stop {
    const char* name;
    Phase phase;
    std::int64_t training_steps;  // > 0: stop the training instead
  };
  for (const Stop stop :
       {Stop{"after rollouts", Phase::Rollouts, 0}, Stop{"in training", Phase::Training, 5},
        Stop{"after training", Phase::Training, 0},
        Stop{"after evaluation", Phase::Evaluation, 0}}) {
    SCOPED_TRACE(stop.name);
    fs::remove_all(run);
    DaggerHooks hooks = quiet();
    if (stop.training_steps > 0) {
      hooks.stop_training_after_steps = stop.training_steps;
    } else {
      hooks.after_phase = [&](int round, Phase phase) {
        if (round == 1 && phase == stop.phase) throw Killed{};
      };
    }
    bool killed = false;
    try {
      const DaggerSummary s = DaggerRun(config, hooks).run();
      killed = s.stopped;
    } catch (const Killed&) {
      killed = true;
    }
    ASSERT_TRUE(killed);
    EXPECT_FALSE(fs::exists(run / "round_1/round.json"));
    if (stop.training_steps > 0) {
      EXPECT_TRUE(fs::exists(run / "round_1/train/checkpoint.safetensors"));
      EXPECT_FALSE(fs::exists(run / "round_1/trained.json"));
    }
    DaggerConfig again = config;
    again.resume = true;
    again.threads = 2;  // a control field: the result does not depend on it
    const DaggerSummary s = DaggerRun(again, quiet()).run();
    EXPECT_EQ(s.rows.size(), 2u);
    for (const std::string& f : compared) {
      std::string got = bytes_of(run / f);
      if (f == "round_1/rollouts.json") got = rollouts_without_time(got);
      EXPECT_TRUE(got == want[f]) << f << " differs from the uninterrupted run's";
    }
    EXPECT_EQ(without_times(bytes_of(run / "rounds.csv")), want_rows);
  }
}

TEST(DaggerResume, RefusesAFolderOfAnotherRunAndNeedsResumeToContinue) {
  TempDir dir("refuse");
  const Files in = small_inputs(dir);
  DaggerConfig config = testing::small_config(in.model, in.dataset, dir / "run");
  config.rounds = 1;
  config.episodes_per_round = 2;
  DaggerRun(config, quiet()).run();
  try {
    DaggerRun(config, quiet());
    FAIL() << "a folder holding a run was taken without resume";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  DaggerConfig other = config;
  other.resume = true;
  other.beta = 0.25;
  other.evaluation = parse_scenario_list("static,side", "test");
  try {
    DaggerRun(other, quiet());
    FAIL() << "another run's folder was resumed";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("beta: 0.5 in the run folder, 0.25 now"), std::string::npos) << m;
    EXPECT_NE(m.find("evaluation"), std::string::npos) << m;
  }
  // Another starting model (same path, other contents) is refused too.
  testing::write_small_model(in.model, in.dataset, 99);
  DaggerConfig moved = config;
  moved.resume = true;
  try {
    DaggerRun(moved, quiet());
    FAIL() << "a changed starting model was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("other contents than the run's starting model"),
              std::string::npos)
        << e.what();
  }
}

TEST(DaggerRun, RefusesAModelThatOpensWiderThanItsDatasetsLabels) {
  TempDir dir("opening");
  const Files in = small_inputs(dir);
  // A model without a recorded setup is read with the old default opening (0.10 m); the
  // dataset's labels were made for the generator's 0.08 m.
  nn::Model m = nn::load_model(in.model);
  m.setup.reset();
  nn::save_model(m, in.model);
  try {
    DaggerRun(testing::small_config(in.model, in.dataset, dir / "run"), quiet());
    FAIL() << "a model of another opening was rolled out on this dataset";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gripper_max_width 0.1 m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0.08 m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace seegrasp::dagger

namespace seegrasp::dagger {
namespace {

// A dataset of the turning expert (boxes at random yaw) and a random learner with a yaw output.
Files turning_inputs(const TempDir& dir) {
  Files f{dir / "d0.h5", dir / "start.safetensors"};
  expert::GeneratorConfig g = testing::small_generator();
  g.object.shapes = {sim::ObjectShape::Kind::Box};
  g.turn_hand = true;
  g.image.shape = vision::IconicShape::Ellipse;
  expert::GenerationOptions options;
  options.pairs = 150;
  options.threads = 1;
  options.valid_fraction = 0.25;
  expert::generate_dataset(f.dataset, g, options);
  testing::write_small_model(f.model, f.dataset);
  nn::Model m = nn::load_model(f.model);
  nn::Architecture a = m.architecture;
  a.yaw_output = true;
  nn::Model turning = nn::Model::random(a, 5);
  turning.label_normalization = m.label_normalization;
  turning.label_normalization->yaw_rate_limit = g.yaw_rate_limit;
  turning.setup = m.setup;
  turning.setup->iconic_shape = vision::IconicShape::Ellipse;
  turning.setup->min_elongation = g.image.min_elongation;
  nn::save_model(turning, f.model);
  return f;
}

// A round of a learner that turns the hand keeps the dataset's yaw labels and labels its own
// states' yaw with the turning expert; a learner of the other output set is refused.
TEST(DaggerRound, ALearnerThatTurnsTheHandGetsYawLabelsInTheAggregate) {
  TempDir dir("yaw");
  const Files in = turning_inputs(dir);
  DaggerConfig config = testing::small_config(in.model, in.dataset, dir / "run");
  config.rollouts = parse_scenario_list("static", "test");
  config.episode.objects = {sim::ObjectShape::Kind::Box};
  DaggerRun(config, quiet()).run();
  const dataset::Reader before(in.dataset), after(dir / "run/round_1/dataset.h5");
  ASSERT_TRUE(after.has_yaw()) << "the aggregate dropped the yaw labels";
  EXPECT_EQ(after.yaw_rate_limit(), before.yaw_rate_limit());
  ASSERT_GT(after.demos().size(), before.demos().size());
  for (std::size_t i = 0; i < before.demos().size(); ++i) {
    const auto a = before.yaw_actions(before.demos()[i].demo);
    const auto b = after.yaw_actions(after.demos()[i].demo);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "demo " << i << " changed";
  }
  int turning = 0;
  for (std::size_t i = before.demos().size(); i < after.demos().size(); ++i) {
    const dataset::DemoInfo& d = after.demos()[i];
    const auto yaw = after.yaw_actions(d.demo);
    ASSERT_EQ(yaw.size(), d.num_samples) << "rollout demo " << i;
    for (float y : yaw) turning += std::abs(y - 0.5f) > 0.05f;
  }
  EXPECT_GT(turning, 0) << "boxes at random yaw: some rollout labels turn the hand";

  // The plain learner on the turning dataset: refused, naming the yaw labels.
  testing::write_small_model(in.model, in.dataset);
  try {
    DaggerRun(testing::small_config(in.model, in.dataset, dir / "run2"), quiet());
    FAIL() << "a learner without a yaw output was rolled out on yaw labels";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("yaw_rate_limit"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace seegrasp::dagger
