#include "seegrasp/dagger/dagger_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/dagger/aggregate_dataset.hpp"
#include "seegrasp/dagger/rollouts.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/report/round_figure.hpp"
#include "seegrasp/train/trainer.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kRunFormat = "seegrasp-dagger-run";
constexpr std::uintmax_t kMaxJsonBytes = std::uintmax_t{64} << 20;
constexpr std::uintmax_t kMaxModelBytes = std::uintmax_t{8} << 30;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
double number_of(const Json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

Json read_json(const fs::path& path) {
  const std::string text = read_file(path, kMaxJsonBytes);
  check_json_nesting(text, path.string());
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    throw FormatError(path.string() + ": not JSON (" + e.what() + ")");
  }
}

void write_json(const fs::path& path, const Json& j) {
  write_file_atomically(path, j.dump(2) + "\n");
}

// Streams of round k, each a fixed mix of the seed (so that none coincides with another).
std::uint64_t mix(std::uint64_t seed, std::uint64_t salt, int round) {
  std::uint64_t state = seed ^ salt;
  state = splitmix64(state) + static_cast<std::uint64_t>(round);
  return splitmix64(state);
}
constexpr std::uint64_t kRolloutSalt = 0x64616767722d726fULL;  // "daggr-ro"
constexpr std::uint64_t kTrainSalt = 0x64616767722d7472ULL;    // "daggr-tr"
constexpr std::uint64_t kSplitSalt = 0x64616767722d7370ULL;    // "daggr-sp"

// What identifies the starting dataset's contents without hashing its images: the generator's
// configuration, the demonstrations' sizes, every label and the split.
std::string dataset_fingerprint(const dataset::Reader& reader) {
  std::string bytes = reader.env_args();
  for (const dataset::DemoInfo& d : reader.demos()) {
    bytes.append(reinterpret_cast<const char*>(&d.num_samples), sizeof d.num_samples);
    const auto a = reader.actions(d.demo);
    bytes.append(reinterpret_cast<const char*>(a.data()), a.size_bytes());
  }
  for (std::uint32_t v : reader.split(dataset::kValidSplit)) {
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  return dataset::fnv1a64_hex(bytes);
}

// The MSE (normalised units, mean of the 4 outputs) of `model` on the samples of `demos`. One
// thread: the inference session's sums are not bit-identical across thread counts, and the
// result must not depend on --threads.
double validation_loss(const nn::Model& model, const dataset::Reader& reader,
                       const std::vector<std::uint32_t>& demos) {
  nn::InferenceSession session(model, nn::InferenceOptions{.threads = 1});
  const dataset::ImageFormat f = reader.image_format();
  std::vector<std::uint8_t> target(f.bytes()), current_target, images;
  std::vector<float> labels;
  std::vector<dataset::SampleRef> refs;
  double sum = 0.0;
  std::uint64_t count = 0;
  for (std::uint32_t demo : demos) {
    reader.read_target_image(demo, target);
    if (target != current_target) {
      session.set_target(nn::ImageView{target.data(), f.height, f.width, f.channels,
                                       static_cast<std::ptrdiff_t>(f.width * f.channels)});
      current_target = target;
    }
    const std::uint64_t n = reader.demo(demo).num_samples;
    refs.resize(n);
    for (std::uint32_t k = 0; k < n; ++k) refs[k] = {demo, k};
    images.resize(n * f.bytes());
    labels.resize(n * dataset::kActionDim);
    reader.read_samples(refs, images, labels);
    for (std::uint64_t k = 0; k < n; ++k) {
      const nn::RawOutput out = session.predict(
          nn::ImageView{images.data() + k * f.bytes(), f.height, f.width, f.channels,
                        static_cast<std::ptrdiff_t>(f.width * f.channels)});
      for (std::size_t i = 0; i < 4; ++i) {
        const double e = double(out[i]) - double(labels[k * 4 + i]);
        sum += e * e;
      }
      ++count;
    }
  }
  return count > 0 ? sum / double(count * 4) : std::numeric_limits<double>::quiet_NaN();
}

// "dynamic:0.05" -> "dynamic_0p05": a column or file name without ':' or '.'.
std::string file_name(const ScenarioSpec& s) {
  std::string name = s.name();
  for (char& c : name) {
    if (c == ':') c = '_';
    if (c == '.') c = 'p';
  }
  return name;
}

Json row_json(const RoundRow& r, const std::vector<ScenarioSpec>& evaluation) {
  Json j;
  j["round"] = r.round;
  j["beta"] = r.beta;
  j["episodes"] = r.episodes;
  j["demos_added"] = r.demos_added;
  j["pairs_added"] = r.pairs_added;
  j["pairs_total"] = r.pairs_total;
  j["expert_share"] = number(r.expert_share);
  j["learner_loss"] = number(r.learner_loss);
  j["valid_loss"] = number(r.valid_loss);
  j["valid_loss_initial_split"] = number(r.valid_loss_initial_split);
  Json success = Json::object(), error = Json::object();
  for (std::size_t i = 0; i < evaluation.size(); ++i) {
    success[evaluation[i].name()] = number(r.success[i]);
    error[evaluation[i].name()] = number(r.final_error_mm[i]);
  }
  j["success"] = success;
  j["final_error_mm_median"] = error;
  j["rollout_s"] = r.rollout_s;
  j["train_s"] = r.train_s;
  j["eval_s"] = r.eval_s;
  return j;
}

RoundRow row_from_json(const Json& j, const std::vector<ScenarioSpec>& evaluation,
                       const fs::path& path) {
  try {
    RoundRow r;
    r.round = j.at("round").get<int>();
    r.beta = j.at("beta").get<double>();
    r.episodes = j.at("episodes").get<int>();
    r.demos_added = j.at("demos_added").get<int>();
    r.pairs_added = j.at("pairs_added").get<std::uint64_t>();
    r.pairs_total = j.at("pairs_total").get<std::uint64_t>();
    r.expert_share = number_of(j.at("expert_share"));
    r.learner_loss = number_of(j.at("learner_loss"));
    r.valid_loss = number_of(j.at("valid_loss"));
    r.valid_loss_initial_split = number_of(j.at("valid_loss_initial_split"));
    for (const ScenarioSpec& s : evaluation) {
      r.success.push_back(number_of(j.at("success").at(s.name())));
      r.final_error_mm.push_back(number_of(j.at("final_error_mm_median").at(s.name())));
    }
    r.rollout_s = j.at("rollout_s").get<double>();
    r.train_s = j.at("train_s").get<double>();
    r.eval_s = j.at("eval_s").get<double>();
    return r;
  } catch (const Json::exception& e) {
    throw FormatError(path.string() + ": not a round record of this run (" + e.what() + ")");
  }
}

void write_figure(const fs::path& png, const std::vector<ScenarioSpec>& evaluation,
                  const std::vector<RoundRow>& rows) {
  std::vector<int> rounds;
  for (const RoundRow& r : rows) rounds.push_back(r.round);
  std::vector<report::RoundSeries> series;
  for (std::size_t i = 0; i < evaluation.size(); ++i) {
    report::RoundSeries s{.label = evaluation[i].name(), .success = {}};
    for (const RoundRow& r : rows) s.success.push_back(r.success.at(i));
    series.push_back(std::move(s));
  }
  report::write_round_figure(rounds, series, png);
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

}  // namespace

std::vector<std::string> rounds_csv_header(const std::vector<ScenarioSpec>& evaluation) {
  std::vector<std::string> h = {
      "round",       "beta",         "episodes",     "demos_added", "pairs_added",
      "pairs_total", "expert_share", "learner_loss", "valid_loss",  "valid_loss_initial_split"};
  for (const ScenarioSpec& s : evaluation) h.push_back("success_" + file_name(s));
  for (const ScenarioSpec& s : evaluation) h.push_back("final_error_mm_" + file_name(s));
  for (const char* t : {"rollout_s", "train_s", "eval_s"}) h.push_back(t);
  return h;
}

std::string rounds_csv(const std::vector<ScenarioSpec>& evaluation,
                       const std::vector<RoundRow>& rows) {
  std::string out;
  const std::vector<std::string> header = rounds_csv_header(evaluation);
  for (std::size_t i = 0; i < header.size(); ++i) out += (i ? "," : "") + header[i];
  out += "\n";
  for (const RoundRow& r : rows) {
    std::vector<std::string> f = {
        std::to_string(r.round),       csv_number(r.beta),
        std::to_string(r.episodes),    std::to_string(r.demos_added),
        std::to_string(r.pairs_added), std::to_string(r.pairs_total),
        csv_number(r.expert_share),    csv_number(r.learner_loss),
        csv_number(r.valid_loss),      csv_number(r.valid_loss_initial_split)};
    for (double v : r.success) f.push_back(csv_number(v));
    for (double v : r.final_error_mm) f.push_back(csv_number(v));
    for (double v : {r.rollout_s, r.train_s, r.eval_s}) {
      std::ostringstream t;
      t.setf(std::ios::fixed);
      t.precision(1);
      t << v;
      f.push_back(t.str());
    }
    for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += "\n";
  }
  return out;
}

struct DaggerRun::Impl {
  DaggerConfig config;
  DaggerHooks hooks;
  std::string model_hash;
  std::string dataset_hash;
  std::string dataset_digest;  // Reader::content_digest() of the starting dataset
  std::size_t initial_demos = 0;
  std::vector<std::uint32_t> initial_valid;  // the starting dataset's mask/valid, renumbered

  fs::path round_dir(int k) const { return config.run_dir / ("round_" + std::to_string(k)); }
  fs::path learner(int k) const {  // the policy rolled out in round k (trained in round k-1)
    return k <= 1 ? config.model : round_dir(k - 1) / "train" / "model.safetensors";
  }
  fs::path dataset_of(int k) const {  // the dataset round k's policy was trained on
    return k == 0 ? config.dataset : round_dir(k) / "dataset.h5";
  }

  void say(const std::string& text) const {
    if (hooks.message) {
      hooks.message(text);
    } else if (hooks.progress != nullptr) {
      std::fprintf(hooks.progress, "dagger: %s\n", text.c_str());
      std::fflush(hooks.progress);
    }
  }
  void after(int round, Phase phase) const {
    if (hooks.after_phase) hooks.after_phase(round, phase);
  }

  Impl(DaggerConfig c, DaggerHooks h) : config(std::move(c)), hooks(std::move(h)) {
    config.validate();
    model_hash = dataset::fnv1a64_hex(read_file(config.model, kMaxModelBytes));
    const nn::Model model = nn::load_model(config.model);
    const dataset::Reader reader(config.dataset);
    dataset_hash = dataset_fingerprint(reader);
    dataset_digest = reader.content_digest();
    check_pair(model, reader, config.model.string());
    initial_demos = reader.demos().size();
    // Label the rollouts with the field the dataset's labels came from.
    config.episode.funnel_slope = funnel_slope_of(reader.env_args(), reader.name());
    // The aggregate renumbers demos in file order (aggregate_dataset.hpp).
    const auto& demos = reader.demos();
    for (std::uint32_t v : reader.split(dataset::kValidSplit)) {
      for (std::size_t i = 0; i < demos.size(); ++i) {
        if (demos[i].demo == v) initial_valid.push_back(static_cast<std::uint32_t>(i));
      }
    }
    std::sort(initial_valid.begin(), initial_valid.end());
    inspect_folder();
  }

  // The expert field's funnel recorded in env_args (field.funnel_slope); 0, the straight field,
  // for a dataset made before the funnel existed.
  static double funnel_slope_of(const std::string& env_args, const std::string& name) {
    const Json env = Json::parse(env_args, nullptr, false);
    if (!env.is_object()) return 0.0;
    const auto field = env.find("field");
    if (field == env.end() || !field->is_object()) return 0.0;
    const auto slope = field->find("funnel_slope");
    if (slope == field->end()) return 0.0;
    if (!slope->is_number() || !(slope->get<double>() >= 0.0)) {
      throw FormatError(name + ": env_args field.funnel_slope = " + slope->dump() +
                        ": expected a number >= 0");
    }
    return slope->get<double>();
  }

  // The model must speak the dataset's language: its images and its labels.
  void check_pair(const nn::Model& model, const dataset::Reader& reader,
                  const std::string& model_name) const {
    const nn::Architecture& a = model.architecture;
    const dataset::ImageFormat f = reader.image_format();
    if (a.input_size != f.width || a.input_size != f.height || a.input_channels() != f.channels) {
      throw ConfigError(model_name + ": takes " + std::to_string(a.input_size) + "x" +
                        std::to_string(a.input_size) + "x" + std::to_string(a.input_channels()) +
                        " images, but " + reader.name() + " holds " + std::to_string(f.height) +
                        "x" + std::to_string(f.width) + "x" + std::to_string(f.channels));
    }
    if (!model.label_normalization) {
      throw FormatError(model_name +
                        ": no label normalisation: expected a model written by "
                        "seegrasp train");
    }
    for (std::size_t i = 0; i < 4; ++i) {
      if (model.label_normalization->action_min[i] != reader.action_min()[i] ||
          model.label_normalization->action_max[i] != reader.action_max()[i]) {
        throw ConfigError(model_name + ": its label normalisation (output " + std::to_string(i) +
                          ": [" + std::to_string(model.label_normalization->action_min[i]) + ", " +
                          std::to_string(model.label_normalization->action_max[i]) +
                          "]) differs from " + reader.name() + "'s action_min/action_max ([" +
                          std::to_string(reader.action_min()[i]) + ", " +
                          std::to_string(reader.action_max()[i]) +
                          "]): expected the dataset the model was trained on");
      }
    }
    // The rollouts and the aggregate assume the fixed target disc (checked again per round).
    if (model.setup && model.setup->per_camera_target()) {
      std::ostringstream m;
      m << model_name << ": trained with per-camera targets (target_reference_fov_deg "
        << model.setup->target_reference_fov_deg
        << "): dagger labels rollouts against the fixed target disc only; expected a model "
           "trained without --per-camera-target";
      throw ConfigError(m.str());
    }
    // The width labels' scale: the rollouts record widths at the model's opening (what the
    // controller commands), which must be the dataset's (what its labels mean).
    const Json env = Json::parse(reader.env_args(), nullptr, false);
    const auto recorded = env.is_object() ? env.find("gripper_max_width_m") : env.end();
    if (env.is_object() && recorded != env.end() && recorded->is_number()) {
      const double opening = model.setup.value_or(nn::ModelSetup{}).gripper_max_width;
      if (recorded->get<double>() != opening) {
        std::ostringstream m;
        m << model_name << ": opens to gripper_max_width " << opening << " m"
          << (model.setup ? "" : " (the defaults of a file that records no setup)") << ", but "
          << reader.name() << " was made with " << recorded->get<double>()
          << " m (env_args gripper_max_width_m): expected the dataset the model was trained on";
        throw ConfigError(m.str());
      }
    }
  }

  Json identity() const {
    Json j;
    j["format"] = kRunFormat;
    j["version"] = 1;
    j["result_fields"] = Json::parse(result_fields_json(config));
    j["model"] = config.model.string();
    j["model_fnv1a64"] = model_hash;
    j["dataset"] = config.dataset.string();
    j["dataset_fingerprint"] = dataset_hash;
    j["dataset_content_digest"] = dataset_digest;
    return j;
  }

  void inspect_folder() const {
    const fs::path path = config.run_dir / "config.json";
    if (!fs::exists(path)) return;
    if (!config.resume) {
      throw ConfigError(config.run_dir.string() +
                        " already holds a DAgger run (config.json): "
                        "pass --resume to continue it, or choose another --out");
    }
    const Json saved = read_json(path);
    if (saved.value("format", "") != kRunFormat) {
      throw FormatError(path.string() + ": not a seegrasp dagger run folder's config.json");
    }
    const Json now = identity();
    std::vector<std::string> differences;
    const Json& a = saved["result_fields"];
    const Json& b = now["result_fields"];
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key) || a[key] != value) {
        differences.push_back(key + ": " + (a.contains(key) ? a[key].dump() : "absent") +
                              " in the run folder, " + value.dump() + " now");
      }
    }
    if (saved.value("model_fnv1a64", "") != model_hash) {
      differences.push_back("model: " + config.model.string() +
                            " has other contents than the run's starting model");
    }
    // Runs started by an older seegrasp recorded no content digest: those compare without it.
    if (saved.value("dataset_fingerprint", "") != dataset_hash ||
        (saved.contains("dataset_content_digest") &&
         saved.value("dataset_content_digest", "") != dataset_digest)) {
      differences.push_back("dataset: " + config.dataset.string() +
                            " has other contents than the run's starting dataset");
    }
    if (!differences.empty()) {
      std::string text = config.run_dir.string() + " holds a DAgger run with other settings:";
      for (const std::string& d : differences) text += "\n  " + d;
      throw ConfigError(text);
    }
  }

  eval::EvalConfig held_out(const ScenarioSpec& s, const fs::path& model) const {
    eval::EvalConfig e = s.apply(config.episode, config.max_time_s);
    e.controller = eval::ControllerKind::Policy;
    e.model = model;
    e.episodes = config.eval_episodes;
    e.seed = config.eval_seed;
    e.threads = config.threads;
    return e;
  }

  // The held-out evaluation of `model` into round k's eval folder (files that exist are kept).
  void evaluate_round(int k, const fs::path& model, RoundRow& row) {
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path folder = round_dir(k) / "eval";
    fs::create_directories(folder);
    const int total = config.eval_episodes * static_cast<int>(config.evaluation.size());
    Progress progress("round " + std::to_string(k) + " evaluation",
                      static_cast<std::uint64_t>(total), "episodes", hooks.progress);
    int before = 0;
    bool ran = false;
    for (const ScenarioSpec& s : config.evaluation) {
      const fs::path path = folder / (file_name(s) + ".json");
      if (!fs::exists(path)) {
        eval::EvaluateOptions options;
        options.on_progress = [&](int done, int) {
          progress.update(static_cast<std::uint64_t>(before + done), s.name());
        };
        const eval::Evaluation e = eval::evaluate(held_out(s, model), options);
        eval::write_json(path, eval::to_json(e));
        ran = true;
      }
      before += config.eval_episodes;
      progress.update(static_cast<std::uint64_t>(before), s.name());
      const eval::Aggregate a =
          eval::aggregate_from_json(read_file(path, kMaxJsonBytes), path.string());
      row.success.push_back(a.success_rate);
      row.final_error_mm.push_back(a.final_error_mm_median);
    }
    progress.finish();
    if (ran) row.eval_s = seconds_since(t0);
  }

  void write_round(const RoundRow& row, std::vector<RoundRow>& rows) {
    write_json(round_dir(row.round) / "round.json", row_json(row, config.evaluation));
    rows.push_back(row);
    write_file_atomically(config.run_dir / "rounds.csv", rounds_csv(config.evaluation, rows));
    write_figure(config.run_dir / "success_vs_round.png", config.evaluation, rows);
  }

  RoundRow round_zero() {
    RoundRow row;
    row.round = 0;
    const dataset::Reader reader(config.dataset);
    row.demos_added = static_cast<int>(reader.demos().size());
    row.pairs_added = row.pairs_total = reader.total_samples();
    say("round 0: the starting policy " + config.model.string() + " on the held-out set");
    const nn::Model model = nn::load_model(config.model);
    std::vector<std::uint32_t> valid = reader.split(dataset::kValidSplit);
    row.valid_loss = row.valid_loss_initial_split = validation_loss(model, reader, valid);
    evaluate_round(0, config.model, row);
    return row;
  }

  // Round k's rollouts and aggregate dataset; returns the rollout summary as stored.
  Json rollouts(int k) {
    const fs::path dir = round_dir(k);
    const fs::path dataset_path = dir / "dataset.h5";
    const fs::path summary_path = dir / "rollouts.json";
    if (fs::exists(dataset_path) && fs::exists(summary_path)) return read_json(summary_path);
    fs::create_directories(dir);
    const auto t0 = std::chrono::steady_clock::now();
    const double beta = std::pow(config.beta, k);
    const fs::path learner_path = learner(k);
    auto model = std::make_shared<const nn::Model>(nn::load_model(learner_path));

    Json record;
    record["round"] = k;
    record["beta"] = beta;
    record["episodes"] = config.episodes_per_round;
    record["scenarios"] = scenario_list_name(config.rollouts);
    record["feed_forward"] = config.feed_forward;
    record["max_samples_per_episode"] = config.max_samples_per_episode;
    record["learner"] = learner_path.filename().string();
    record["learner_fnv1a64"] = dataset::fnv1a64_hex(read_file(learner_path, kMaxModelBytes));
    record["seed"] = config.seed;
    {
      const dataset::Reader previous(dataset_of(k - 1));
      check_pair(*model, previous, learner_path.string());
    }
    say("round " + std::to_string(k) + ": copying " + dataset_of(k - 1).string() + " into " +
        dataset_path.string());
    AggregateDataset aggregate(dataset_of(k - 1), dataset_path,
                               {.round_record = record.dump(),
                                .valid_fraction = config.valid_fraction,
                                .split_seed = mix(config.seed, kSplitSalt, k)});
    // The rollouts' target image is the one evaluation draws; the dataset's must be the same.
    const nn::Architecture& a = model->architecture;
    cv::Mat target;
    vision::render_target_image({.size = a.input_size, .channels = a.input_channels()},
                                vision::TargetImageConfig{}, target);
    const std::vector<std::uint8_t> bytes(target.data,
                                          target.data + target.total() * target.elemSize());
    if (aggregate.shared_target() != bytes) {
      throw ConfigError(dataset_of(k - 1).string() +
                        ": its demonstrations' target image is not the fixed target disc the "
                        "controller and the evaluation use: expected a dataset from seegrasp "
                        "generate with the default target");
    }

    RolloutRequest request;
    request.model = model;
    request.model_path = learner_path;
    request.mixture.beta = beta;
    request.mixture.feed_forward = config.feed_forward;
    const nn::ModelSetup setup = model->setup.value_or(nn::ModelSetup{});
    const expert::GeneratorConfig sampling =
        eval::sampling_config(config.episode, a.input_size, &setup);
    request.mixture.field = sampling.field;
    request.mixture.velocity_limit = sampling.velocity_limit;
    request.scenarios = config.rollouts;
    request.episodes = config.episodes_per_round;
    request.stream = mix(config.seed, kRolloutSalt, k);
    request.held_out_seed = config.eval_seed;
    request.episode = config.episode;
    request.episode.threads = config.threads;
    request.max_time_s = config.max_time_s;
    request.max_samples_per_episode = config.max_samples_per_episode;
    std::ostringstream beta_text;
    beta_text << beta;
    say("round " + std::to_string(k) + ": rolling out " + learner_path.string() + " with beta " +
        beta_text.str() + " (" + std::to_string(config.episodes_per_round) + " episodes over " +
        scenario_list_name(config.rollouts) + ")");
    Progress progress("round " + std::to_string(k) + " rollouts",
                      static_cast<std::uint64_t>(config.episodes_per_round), "episodes",
                      hooks.progress);
    request.on_progress = [&](int done, int) {
      progress.update(
          static_cast<std::uint64_t>(done),
          std::to_string(aggregate.next_index() - aggregate.first_new_demo()) + " demos");
    };
    const RolloutSummary summary =
        roll_out(request, [&](dataset::Demo&& demo) { aggregate.add(std::move(demo)); });
    progress.finish(std::to_string(summary.pairs) + " pairs");

    Json j;
    j["round"] = k;
    j["beta"] = beta;
    j["learner"] = learner_path.string();
    j["episodes"] = config.episodes_per_round;
    j["demos"] = summary.demos;
    j["pairs"] = summary.pairs;
    j["expert_ticks"] = summary.expert_ticks;
    j["learner_loss"] = number(summary.learner_loss);
    j["learner_mse"] = {number(summary.learner_mse[0]), number(summary.learner_mse[1]),
                        number(summary.learner_mse[2]), number(summary.learner_mse[3])};
    Json per = Json::array();
    for (const ScenarioRollouts& s : summary.scenarios) {
      per.push_back({{"scenario", s.scenario},
                     {"eval_seed", s.eval_seed},
                     {"episodes", s.episodes},
                     {"successes", s.successes},
                     {"demos", s.demos},
                     {"pairs", s.pairs},
                     {"expert_ticks", s.expert_ticks}});
    }
    j["scenarios"] = per;
    j["rollout_s"] = seconds_since(t0);
    // rollouts.json first: a kill before the dataset's rename redoes both, identically.
    write_json(summary_path, j);
    aggregate.finish();
    return j;
  }

  // Round k's training; returns the stored summary, or nullopt when stopped early (tests).
  std::optional<Json> retrain(int k) {
    const fs::path dir = round_dir(k);
    const fs::path done = dir / "trained.json";
    if (fs::exists(done)) return read_json(done);
    train::TrainerConfig t = train::TrainerConfig::for_preset("quick");
    t.dataset = dir / "dataset.h5";
    t.init = learner(k);
    t.run_dir = dir / "train";
    t.optimizer = train::OptimizerKind::Adam;
    t.learning_rate = config.retrain.learning_rate;
    t.lr_step_epochs = config.retrain.lr_step_epochs;
    t.lr_gamma = config.retrain.lr_gamma;
    t.batch_size = config.retrain.batch_size;
    t.epochs = config.retrain.epochs;
    t.seed = mix(config.seed, kTrainSalt, k);
    t.threads = config.threads;
    t.checkpoint_every_steps = config.checkpoint_every_steps;
    t.resume = fs::exists(t.run_dir / "config.json");
    t.stop_after_steps = hooks.stop_training_after_steps;
    say("round " + std::to_string(k) + ": " + (t.resume ? "resuming training" : "training") +
        " from " + t.init.string() + " on " + t.dataset.string() + " (" + std::to_string(t.epochs) +
        " epochs)");
    train::TrainerHooks th;
    th.progress = hooks.progress;
    th.message = hooks.message;
    train::Trainer trainer(t, th);
    const train::TrainingSummary s = trainer.run();
    if (s.stopped_early) return std::nullopt;
    Json j;
    j["steps"] = s.steps;
    j["epochs"] = s.epochs;
    j["best_valid_loss"] = number(s.best_valid_loss);
    j["best_step"] = s.best_step;
    j["final_valid_loss"] = number(s.final_validation.loss);
    j["final_train_loss"] = number(s.final_train_loss);
    j["train_pairs_per_s"] = s.train_pairs_per_s;
    j["train_s"] = s.wall_s;
    write_json(done, j);
    return j;
  }

  DaggerSummary run() {
    const auto t0 = std::chrono::steady_clock::now();
    fs::create_directories(config.run_dir);
    const fs::path config_path = config.run_dir / "config.json";
    if (!fs::exists(config_path)) write_json(config_path, identity());

    DaggerSummary summary;
    std::vector<RoundRow>& rows = summary.rows;
    for (int k = 0; k <= config.rounds; ++k) {
      const fs::path done = round_dir(k) / "round.json";
      if (fs::exists(done)) {
        rows.push_back(row_from_json(read_json(done), config.evaluation, done));
        continue;
      }
      // The rows so far are the files' (a resumed run rewrites rounds.csv from them).
      if (k == 0) {
        RoundRow row = round_zero();
        after(0, Phase::Evaluation);
        write_round(row, rows);
        after(0, Phase::Round);
        continue;
      }
      RoundRow row;
      row.round = k;
      const Json r = rollouts(k);
      after(k, Phase::Rollouts);
      row.beta = r.at("beta").get<double>();
      row.episodes = r.at("episodes").get<int>();
      row.demos_added = r.at("demos").get<int>();
      row.pairs_added = r.at("pairs").get<std::uint64_t>();
      row.expert_share = row.pairs_added > 0
                             ? r.at("expert_ticks").get<double>() / double(row.pairs_added)
                             : RoundRow::kNaN;
      row.learner_loss = number_of(r.at("learner_loss"));
      row.rollout_s = r.at("rollout_s").get<double>();

      const std::optional<Json> trained = retrain(k);
      if (!trained) {
        summary.stopped = true;
        break;
      }
      after(k, Phase::Training);
      row.valid_loss = number_of(trained->at("best_valid_loss"));
      row.train_s = trained->at("train_s").get<double>();

      const fs::path model_path = round_dir(k) / "train" / "model.safetensors";
      {
        const dataset::Reader reader(dataset_of(k));
        row.pairs_total = reader.total_samples();
        const nn::Model model = nn::load_model(model_path);
        row.valid_loss_initial_split = validation_loss(model, reader, initial_valid);
      }
      evaluate_round(k, model_path, row);
      after(k, Phase::Evaluation);
      write_round(row, rows);
      after(k, Phase::Round);
    }
    if (!rows.empty() && !summary.stopped) {
      // The files reflect exactly the rows of this config (a shorter --rounds included).
      write_file_atomically(config.run_dir / "rounds.csv", rounds_csv(config.evaluation, rows));
      write_figure(config.run_dir / "success_vs_round.png", config.evaluation, rows);
    }
    summary.wall_s = seconds_since(t0);
    return summary;
  }
};

DaggerRun::DaggerRun(DaggerConfig config, DaggerHooks hooks)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(hooks))) {}
DaggerRun::~DaggerRun() = default;
DaggerSummary DaggerRun::run() { return impl_->run(); }
const DaggerConfig& DaggerRun::config() const { return impl_->config; }

}  // namespace seegrasp::dagger
