// A round's held-out evaluation (the policy on the evaluation scenarios, one JSON file each)
// and the validation losses that rounds.csv reports.
#include <chrono>
#include <limits>

#include "dagger_run_impl.hpp"
#include "rounds_table.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/nn/inference_session.hpp"

namespace seegrasp::dagger {

namespace fs = std::filesystem;

namespace detail {

// One thread: the inference session's sums are not bit-identical across thread counts, and
// the result must not depend on --threads.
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

}  // namespace detail

eval::EvalConfig DaggerRun::Impl::held_out(const ScenarioSpec& s, const fs::path& model) const {
  eval::EvalConfig e = s.apply(config.episode, config.max_time_s);
  e.controller = eval::ControllerKind::Policy;
  e.model = model;
  e.episodes = config.eval_episodes;
  e.seed = config.eval_seed;
  e.threads = config.threads;
  return e;
}

void DaggerRun::Impl::evaluate_round(int k, const fs::path& model, RoundRow& row) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path folder = round_dir(k) / "eval";
  fs::create_directories(folder);
  const int total = config.eval_episodes * static_cast<int>(config.evaluation.size());
  Progress progress("round " + std::to_string(k) + " evaluation", static_cast<std::uint64_t>(total),
                    "episodes", hooks.progress);
  int before = 0;
  bool ran = false;
  for (const ScenarioSpec& s : config.evaluation) {
    const fs::path path = folder / (detail::file_name(s) + ".json");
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
        eval::aggregate_from_json(read_file(path, detail::kMaxJsonBytes), path.string());
    row.success.push_back(a.success_rate);
    row.final_error_mm.push_back(a.final_error_mm_median);
  }
  progress.finish();
  if (ran) row.eval_s = detail::seconds_since(t0);
}

RoundRow DaggerRun::Impl::round_zero() {
  RoundRow row;
  row.round = 0;
  const dataset::Reader reader(config.dataset);
  row.demos_added = static_cast<int>(reader.demos().size());
  row.pairs_added = row.pairs_total = reader.total_samples();
  say("round 0: the starting policy " + config.model.string() + " on the held-out set");
  const nn::Model model = nn::load_model(config.model);
  std::vector<std::uint32_t> valid = reader.split(dataset::kValidSplit);
  row.valid_loss = row.valid_loss_initial_split = detail::validation_loss(model, reader, valid);
  evaluate_round(0, config.model, row);
  return row;
}

}  // namespace seegrasp::dagger
