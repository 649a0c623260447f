#include "seegrasp/train/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>

#include "dataset_setup.hpp"
#include "exact_number.hpp"
#include "run_folder.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/progress.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/sample_index.hpp"
#include "seegrasp/nn/optimizer.hpp"
#include "seegrasp/nn/training_session.hpp"
#include "seegrasp/train/training_log.hpp"

namespace seegrasp::train {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using detail::exact_number;
using detail::Json;

namespace {

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// True when no value is NaN or infinite. On the bits (exponent all ones), as an integer OR that
// the compiler vectorises: a float reduction would not be (no reassociation without fast-math),
// and this runs over every gradient every step (100 M values for the paper network).
bool all_finite(std::span<const float> values) {
  std::uint32_t bad = 0;
  for (const float v : values) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bad |= static_cast<std::uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return bad == 0;
}

// Seeds of the run's random streams, one per use, so that they never correlate.
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t state = seed ^ (stream * 0x9e3779b97f4a7c15ULL);
  return splitmix64(state);
}
constexpr std::uint64_t kWeightsStream = 1;
constexpr std::uint64_t kDropoutStream = 2;

}  // namespace

// ---------------------------------------------------------------------------------------------

struct Trainer::Impl {
  TrainerConfig config;
  TrainerHooks hooks;
  dataset::Reader reader;
  dataset::SampleIndex train_index;
  dataset::SampleIndex valid_index;
  std::optional<TargetImages> targets;
  nn::Model model;
  std::optional<SampleOrder> order;
  std::int64_t total_steps = 0;
  std::optional<nn::TrainingSession> session;
  nn::Gradients gradients;
  std::unique_ptr<nn::Adam> adam;
  std::unique_ptr<nn::Sgd> sgd;
  nn::StepLrSchedule schedule;
  TrainerState state;
  detail::RunIdentity identity;
  detail::RunFolder folder;
  bool resumed = false;
  std::vector<std::uint64_t> positions;  // scratch of the loader thread's plan

  Impl(TrainerConfig c, TrainerHooks h)
      : config(checked(std::move(c))),
        hooks(std::move(h)),
        reader(config.dataset, reader_options()),
        train_index(reader, "train"),
        valid_index(reader, "valid"),
        folder(config.run_dir) {}

  // Training reads each image once an epoch in a new order: the reader's chunk cache would only
  // copy every image once more.
  static dataset::ReaderOptions reader_options() {
    dataset::ReaderOptions o;
    o.cache_bytes = 0;
    return o;
  }

  static TrainerConfig checked(TrainerConfig c) {
    c.validate();
    return c;
  }

  void say(const std::string& text) const {
    if (hooks.message) {
      hooks.message(text);
    } else if (hooks.progress != nullptr) {
      std::fprintf(hooks.progress, "train: %s\n", text.c_str());
      std::fflush(hooks.progress);
    }
  }

  bool writer() const { return hooks.parallel.rank == 0; }

  // ---- set-up ----------------------------------------------------------------------------------
  void check_dataset() {
    const std::string name = reader.name();
    if (train_index.empty()) {
      throw ConfigError(name + ": mask/train holds no samples: nothing to train on");
    }
    if (valid_index.empty()) {
      throw ConfigError(name + ": mask/valid holds no samples: the trainer needs a validation "
                        "split to choose model.safetensors (regenerate with more demos)");
    }
    const auto f = reader.image_format();
    if (f.height != f.width || f.height < nn::kMinInputSize || f.height > nn::kMaxInputSize) {
      throw ConfigError(name + ": images are " + std::to_string(f.width) + "x" +
                        std::to_string(f.height) + ", the network takes square images of " +
                        std::to_string(nn::kMinInputSize) + " to " +
                        std::to_string(nn::kMaxInputSize) + " pixels");
    }
  }

  void build_model() {
    const auto f = reader.image_format();
    const nn::PixelFormat format = f.channels == 1 ? nn::PixelFormat::Gray : nn::PixelFormat::Rgb;
    if (!config.init.empty()) {
      model = nn::load_model(config.init, {.input_size = f.height});
      const nn::Architecture& a = model.architecture;
      if (a.pixel_format != format) {
        throw ConfigError(config.init.string() + ": a " + std::to_string(a.input_channels()) +
                          "-channel (" + std::string(nn::pixel_format_name(a.pixel_format)) +
                          ") network, but " + reader.name() + " has " +
                          std::to_string(f.channels) + "-channel (" +
                          std::string(nn::pixel_format_name(format)) +
                          ") images; convert the weights for " +
                          std::string(nn::pixel_format_name(format)) +
                          " (tools/convert_torchvision_alexnet.py --pixel-format)");
      }
      if (a.input_size != f.height) {
        // The convolutions and the adaptive pool work at any input size: the weights carry over.
        say("the network in " + config.init.filename().string() + " was set up for " +
            std::to_string(a.input_size) + "-pixel images; training it on the dataset's " +
            std::to_string(f.height) + "-pixel images");
        model.architecture.input_size = f.height;
      }
      if (a.yaw_output != reader.has_yaw()) {
        throw ConfigError(config.init.string() + ": a network " +
                          (a.yaw_output ? "with" : "without") + " a yaw output, but " +
                          reader.name() + (reader.has_yaw() ? " has" : " has no") +
                          " yaw labels: start from a model with the dataset's output set, or "
                          "from random weights (no --init)");
      }
      identity.init_hash = detail::hash_file(config.init);
    } else {
      nn::Architecture a = nn::Architecture::preset(config.preset);
      a.input_size = f.height;
      a.pixel_format = format;
      a.yaw_output = reader.has_yaw();  // the network outputs what the dataset labels
      model = nn::Model::random(a, stream_seed(config.seed, kWeightsStream));
    }
    if (config.dropout >= 0) model.architecture.dropout = config.dropout;
    model.architecture.validate();
    nn::LabelNormalization labels;
    labels.action_min = reader.action_min();
    labels.action_max = reader.action_max();
    labels.yaw_rate_limit = reader.yaw_rate_limit();
    labels.validate();
    model.label_normalization = labels;
    // What the labels mean on a robot, from how the dataset was made (an --init model's own
    // setup does not carry over: the model learns this dataset's labels).
    model.setup = detail::setup_from_env_args(reader.env_args(), reader.name());
    if (!model.setup && writer()) {
      warn(reader.name() + ": env_args records no setup (gripper_max_width_m, the camera FOV, "
           "world.target.radius_fraction; docs/dataset.md): the model will not record what it "
           "was trained for, and a controller will assume " + nn::ModelSetup{}.to_string());
    }
    model.extra_metadata["trainer_config"] = result_fields_json(config);
    model.extra_metadata["trainer_precision"] =
        std::string(nn::training_precision_name(config.precision));
    model.extra_metadata["trainer_dataset"] = identity.dataset.dump();
  }

  std::string run_hash() const { return identity.run_hash(config, model.architecture); }

  Json run_json() const {
    Json j;
    j["config"] = Json::parse(config_to_json(config));
    j["architecture"] = detail::architecture_json(model.architecture);
    j["dataset"] = identity.dataset;
    j["init_hash"] = identity.init_hash;
    j["steps_per_epoch"] = order->steps_per_epoch();
    j["total_steps"] = total_steps;
    j["train_samples"] = train_index.size();
    j["valid_samples"] = valid_index.size();
    j["run_hash"] = run_hash();
    return j;
  }

  void setup() {
    check_dataset();
    identity.dataset = detail::dataset_fingerprint(reader);
    build_model();
    std::vector<std::uint32_t> demos = train_index.demos();
    demos.insert(demos.end(), valid_index.demos().begin(), valid_index.demos().end());
    targets.emplace(reader, demos);
    order.emplace(train_index.size(), config.batch_size, config.shuffle, config.seed);
    total_steps = config.steps > 0
                      ? config.steps
                      : std::int64_t(config.epochs) * std::int64_t(order->steps_per_epoch());
    session.emplace(model.architecture, model.input_normalization,
                    nn::TrainingOptions{.threads = config.threads, .precision = config.precision});
    gradients = nn::Gradients(model.architecture);
    schedule = {.initial_lr = config.learning_rate,
                .gamma = config.lr_gamma,
                .step_epochs = config.lr_step_epochs};
    schedule.validate();
    if (config.optimizer == OptimizerKind::Adam) {
      adam = std::make_unique<nn::Adam>(model.weights,
                                        nn::AdamConfig{.learning_rate = config.learning_rate});
    } else {
      sgd = std::make_unique<nn::Sgd>(config.learning_rate);
    }
    state.run_hash = run_hash();
    resumed = folder.inspect(config, identity, run_hash(), order->steps_per_epoch(), model.weights,
                             adam.get(), state, [this](const std::string& text) { say(text); });
  }

  // ---- one step --------------------------------------------------------------------------------
  std::uint64_t dropout_seed(std::uint64_t step, std::uint64_t first) const {
    Rng rng = Rng::for_item(stream_seed(config.seed, kDropoutStream), step);
    const std::uint64_t seed = rng.next_u64();
    return first == 0 ? seed : Rng::for_item(seed, first).next_u64();
  }

  double compute_gradient(const LoadedBatch& batch, nn::Gradients& g) {
    g.set_zero();
    // A rank whose slice is empty (a short batch split over many ranks) adds nothing.
    if (batch.size() == 0) return 0.0;
    double loss = session->forward_backward(model.weights, batch.view(), g,
                                            dropout_seed(batch.step, batch.first));
    if (batch.size() != batch.global_size) {
      const double share = double(batch.size()) / double(batch.global_size);
      g.scale(static_cast<float>(share));
      loss *= share;
    }
    return loss;
  }

  std::string divergence_note() const {
    std::string where = "step " + std::to_string(state.step + 1) + " (epoch " +
                        std::to_string(order->epoch_of(std::uint64_t(state.step)) + 1) + ")";
    const fs::path& checkpoint = folder.checkpoint_path();
    std::string keep = fs::exists(checkpoint)
                           ? " The last good checkpoint stays in " + checkpoint.string() + "."
                           : " No checkpoint had been written yet.";
    return where + keep + " Lower --lr, or check the dataset's labels and images.";
  }

  void apply_step(const nn::Gradients& g, double loss) {
    if (!std::isfinite(loss)) {
      throw DivergedError(std::string("training stopped: the loss is ") +
                          (std::isnan(loss) ? "NaN" : "infinite") + " at " + divergence_note());
    }
    for (const auto& t : g.tensors()) {
      if (all_finite(t.span())) continue;
      const float v = *std::find_if(t.values.begin(), t.values.end(),
                                    [](float x) { return !std::isfinite(x); });
      throw DivergedError("training stopped: the gradient of " + t.name + " is " +
                          (std::isnan(v) ? "NaN" : "infinite") + " at " + divergence_note());
    }
    const double lr = schedule.at_epoch(int(order->epoch_of(std::uint64_t(state.step))));
    if (adam) {
      adam->set_learning_rate(lr);
      adam->step(model.weights, g, config.threads);
    } else {
      sgd->set_learning_rate(lr);
      sgd->step(model.weights, g, config.threads);
    }
    ++state.step;
  }

  // This rank's share [lo, hi) of a batch of n pairs.
  std::pair<std::uint64_t, std::uint64_t> share(std::uint64_t n) const {
    const auto r = std::uint64_t(hooks.parallel.rank), R = std::uint64_t(hooks.parallel.ranks);
    return {n * r / R, n * (r + 1) / R};
  }

  // ---- validation ------------------------------------------------------------------------------
  ValidationResult validate() {
    const std::uint64_t n = valid_index.size();
    const std::uint64_t b = std::uint64_t(config.batch_size);
    const std::uint64_t batches = (n + b - 1) / b;
    // Sums in double, batch by batch in file order: the same figures for any thread count.
    // sse[4], sse of final samples, count, count final, sse of the yaw output
    std::array<double, 8> sums{};
    std::vector<std::array<float, 4>> outputs;
    std::vector<float> yaw_outputs;
    const bool yaw = model.architecture.yaw_output;
    {
      BatchLoader loader(
          reader, *targets, batches,
          [&](std::uint64_t k, LoadedBatch& batch) {
            const std::uint64_t size = std::min(b, n - k * b);
            const auto [lo, hi] = share(size);
            batch.step = k;
            batch.first = lo;
            batch.global_size = size;
            valid_index.range(k * b + lo, std::size_t(hi - lo), batch.refs);
          },
          config.prefetch_batches + 1);
      for (std::uint64_t k = 0; k < batches; ++k) {
        const LoadedBatch& batch = loader.next();
        if (batch.size() == 0) continue;
        outputs.resize(batch.size());
        yaw_outputs.resize(yaw ? batch.size() : 0);
        session->evaluate(model.weights, batch.view(), outputs, yaw_outputs);
        for (std::size_t i = 0; i < batch.size(); ++i) {
          const auto& ref = batch.refs[i];
          const std::uint64_t length = reader.demo(ref.demo).num_samples;
          const bool final = 4 * std::uint64_t(ref.index) >= 3 * length;
          double sample = 0.0;
          for (int c = 0; c < 4; ++c) {
            const double e = double(outputs[i][c]) - double(batch.labels[i][c]);
            sums[c] += e * e;
            sample += e * e;
          }
          if (yaw) {
            const double e = double(yaw_outputs[i]) - double(batch.yaw_labels[i]);
            sums[7] += e * e;
            sample += e * e;
          }
          if (final) {
            sums[4] += sample;
            sums[6] += 1;
          }
          sums[5] += 1;
        }
      }
    }
    if (hooks.parallel.sum_values) hooks.parallel.sum_values(sums);
    ValidationResult v;
    v.samples = std::uint64_t(sums[5]);
    double total = 0.0;
    for (int c = 0; c < 4; ++c) {
      v.mse[c] = sums[c] / std::max(1.0, sums[5]);
      total += sums[c];
    }
    const double outputs_per_sample = model.architecture.outputs();
    if (yaw) {
      v.yaw_mse = sums[7] / std::max(1.0, sums[5]);
      total += sums[7];
    }
    v.loss = total / (outputs_per_sample * std::max(1.0, sums[5]));
    v.loss_final = sums[4] / (outputs_per_sample * std::max(1.0, sums[6]));
    return v;
  }

  // ---- files -----------------------------------------------------------------------------------
  void save(const fs::path& path, double valid_loss) {
    model.extra_metadata["trainer_step"] = std::to_string(state.step);
    model.extra_metadata["trainer_valid_loss"] = exact_number(valid_loss);
    nn::save_model(model, path);
  }

  // ---- one session of run() --------------------------------------------------------------------
  // What run() measures between its steps.
  struct Session {
    Clock::time_point start = Clock::now();
    double elapsed_base = 0.0;  // state.elapsed_s when the session started
    TrainingSummary summary;
    std::optional<TrainingLog> log;
    double step_s = 0.0, row_step_s = 0.0, loader_wait_s = 0.0;
    std::vector<double> step_times;  // 8 bytes a step, for the median
    std::uint64_t pairs = 0, row_pairs = 0;
    double last_logged_train = std::numeric_limits<double>::quiet_NaN();
    std::string status;
  };

  // Writes config.json and opens log.csv (rank 0).
  void start_session(Session& s) {
    s.elapsed_base = state.elapsed_s;
    s.summary.start_step = state.step;
    if (writer()) {
      fs::create_directories(config.run_dir);
      write_file_atomically(folder.config_path(), run_json().dump(2) + "\n");
      s.log.emplace(folder.log_path(), resumed ? state.step : 0);
    }
    s.step_times.reserve(std::size_t(std::max<std::int64_t>(0, total_steps - state.step)));
  }

  // The loader's plan for steps [first_step, first_step + k): each rank's share of each batch.
  BatchLoader::Plan training_plan(std::uint64_t first_step) {
    return [this, first_step](std::uint64_t k, LoadedBatch& batch) {
      const std::uint64_t step = first_step + k;
      const std::uint64_t size = std::uint64_t(order->batch_size_at(step));
      const auto [lo, hi] = share(size);
      batch.step = step;
      batch.first = lo;
      batch.global_size = size;
      order->batch_positions(step, lo, hi - lo, positions);
      batch.refs.resize(positions.size());
      for (std::size_t i = 0; i < positions.size(); ++i) {
        batch.refs[i] = train_index[positions[i]];
      }
    };
  }

  // One optimiser step on the loader's next batch (its wait counts in the step's time).
  void train_step(Session& s, BatchLoader& loader) {
    const auto t0 = Clock::now();
    const LoadedBatch& batch = loader.next();
    if (hooks.on_batch) hooks.on_batch(batch);
    double loss = compute_gradient(batch, gradients);
    // Data parallel: every rank ends up with the same summed gradient and loss, so every rank
    // takes the same optimiser step (and the same decision on a non-finite value).
    if (hooks.parallel.sum_gradients) hooks.parallel.sum_gradients(gradients);
    if (hooks.parallel.sum_values) {
      double l[1] = {loss};
      hooks.parallel.sum_values(l);
      loss = l[0];
    }
    apply_step(gradients, loss);
    const double dt = seconds_since(t0);
    s.step_times.push_back(dt);
    s.step_s += dt;
    s.row_step_s += dt;
    const auto global = std::uint64_t(batch.global_size);
    s.pairs += global;
    s.row_pairs += global;
    state.log_loss_sum += loss;
    state.log_loss_count += 1;
  }

  void checkpoint(Session& s) {
    if (!writer()) return;
    const auto t = Clock::now();
    state.elapsed_s = s.elapsed_base + seconds_since(s.start);
    write_checkpoint(folder.checkpoint_path(), model.weights, adam.get(), state);
    s.summary.checkpoint_s += seconds_since(t);
  }

  // Validates; a new best validation loss writes model.safetensors.
  ValidationResult run_validation(Session& s) {
    const auto t = Clock::now();
    const ValidationResult v = validate();
    s.summary.validation_s += seconds_since(t);
    if (!std::isfinite(v.loss)) {
      throw DivergedError("training stopped: the validation loss is not finite after step " +
                          std::to_string(state.step) + "." + divergence_note());
    }
    state.last_valid_step = state.step;
    state.last_valid_loss = v.loss;
    s.summary.final_validation = v;
    if (v.loss < state.best_valid_loss) {
      state.best_valid_loss = v.loss;
      state.best_step = state.step;
      if (writer()) {
        const auto t2 = Clock::now();
        save(folder.model_path(), v.loss);
        s.summary.checkpoint_s += seconds_since(t2);
      }
    }
    return v;
  }

  // A row of log.csv (and the progress line) with the mean training loss since the last row.
  void log_row(Session& s, double lr, const std::optional<ValidationResult>& v) {
    const auto step = std::uint64_t(state.step);
    const double spe = double(order->steps_per_epoch());
    LogRow row;
    row.step = state.step;
    row.epoch = double(step) / spe;
    row.learning_rate = lr;
    if (state.log_loss_count > 0) {
      row.train_loss = state.log_loss_sum / double(state.log_loss_count);
      s.last_logged_train = row.train_loss;
    }
    if (v) {
      row.valid_loss = v->loss;
      row.valid_loss_final = v->loss_final;
      row.valid_mse = v->mse;
    }
    row.pairs_per_s = s.row_step_s > 0 ? double(s.row_pairs) / s.row_step_s : 0.0;
    row.elapsed_s = s.elapsed_base + seconds_since(s.start);
    if (s.log) s.log->append(row);
    state.log_loss_sum = 0.0;
    state.log_loss_count = 0;
    s.row_pairs = 0;
    s.row_step_s = 0.0;
    char text[160];
    std::snprintf(text, sizeof text, "epoch %.2f  loss %.5f%s", row.epoch, row.train_loss,
                  v ? ("  valid " + exact_number(v->loss).substr(0, 8)).c_str() : "");
    s.status = text;
  }

  // After step state.step: validate, log and checkpoint when they are due.
  void after_step(Session& s, double lr) {
    const auto step = std::uint64_t(state.step);
    const std::uint64_t spe = order->steps_per_epoch();
    const bool epoch_end = step % spe == 0;
    const bool last = state.step == total_steps;
    const bool validate_now =
        epoch_end || last ||
        (config.validate_every_steps > 0 && step % std::uint64_t(config.validate_every_steps) == 0);
    std::optional<ValidationResult> v;
    if (validate_now) v = run_validation(s);
    if (validate_now || step % std::uint64_t(config.log_every_steps) == 0) log_row(s, lr, v);
    const bool periodic = config.checkpoint_every_steps > 0 &&
                          step % std::uint64_t(config.checkpoint_every_steps) == 0;
    if (validate_now || epoch_end || last || periodic) checkpoint(s);
  }

  // The end of a run that reached its last step: the final validation (a run resumed after its
  // last step still gets one) and last.safetensors.
  void finish(Session& s) {
    if (state.last_valid_step != state.step) {
      run_validation(s);
      checkpoint(s);
    }
    if (writer()) {
      const auto t = Clock::now();
      save(folder.last_path(), state.last_valid_loss);
      s.summary.checkpoint_s += seconds_since(t);
    }
  }

  TrainingSummary summarise(Session& s) {
    TrainingSummary& summary = s.summary;
    summary.weight_bytes = std::size_t(model.weights.element_count()) * sizeof(float);
    summary.workspace_bytes = session->workspace_bytes();
    summary.steps = state.step;
    summary.epochs = double(state.step) / double(order->steps_per_epoch());
    summary.best_valid_loss = state.best_valid_loss;
    summary.best_step = state.best_step;
    summary.final_train_loss = s.last_logged_train;
    summary.wall_s = seconds_since(s.start);
    summary.loader_wait_s = s.loader_wait_s;
    summary.train_pairs_per_s = s.step_s > 0 ? double(s.pairs) / s.step_s : 0.0;
    summary.overall_pairs_per_s = summary.wall_s > 0 ? double(s.pairs) / summary.wall_s : 0.0;
    if (!s.step_times.empty()) {
      std::nth_element(s.step_times.begin(), s.step_times.begin() + s.step_times.size() / 2,
                       s.step_times.end());
      summary.step_s_median = s.step_times[s.step_times.size() / 2];
      summary.steady_pairs_per_s = double(config.batch_size) / summary.step_s_median;
    }
    if (!std::isfinite(summary.final_validation.loss) || summary.final_validation.samples == 0) {
      summary.final_validation.loss = state.last_valid_loss;
    }
    return summary;
  }

  TrainingSummary run();
};

TrainingSummary Trainer::Impl::run() {
  Session s;
  start_session(s);
  const std::uint64_t spe = order->steps_per_epoch();
  const std::uint64_t remaining_pairs =
      order->pairs_before(std::uint64_t(total_steps)) -
      order->pairs_before(std::uint64_t(std::min(state.step, total_steps)));
  Progress progress("train", remaining_pairs, "pairs", writer() ? hooks.progress : nullptr);

  while (state.step < total_steps) {
    // One loader per epoch (or the rest of one): its thread reads ahead while steps compute.
    const std::uint64_t epoch = order->epoch_of(std::uint64_t(state.step));
    const std::uint64_t end = std::min<std::uint64_t>((epoch + 1) * spe, std::uint64_t(total_steps));
    const std::uint64_t first_step = std::uint64_t(state.step);
    BatchLoader loader(reader, *targets, end - first_step, training_plan(first_step),
                       config.prefetch_batches + 1);
    for (std::uint64_t step = first_step; step < end; ++step) {
      if (hooks.cancel != nullptr && hooks.cancel->load()) {
        s.summary.stopped_early = s.summary.cancelled = true;
        break;
      }
      const double lr = schedule.at_epoch(int(epoch));
      train_step(s, loader);
      if (config.stop_after_steps > 0 && state.step == config.stop_after_steps) {
        // As a kill would: nothing after this step reaches the disk.
        s.summary.stopped_early = true;
        break;
      }
      after_step(s, lr);
      progress.update(s.pairs, s.status);
    }
    s.loader_wait_s += loader.wait_seconds();
    if (s.summary.stopped_early) break;
  }
  if (!s.summary.stopped_early) {
    finish(s);
    progress.finish(s.status);
  }
  return summarise(s);
}

// ---- Trainer ------------------------------------------------------------------------------------

Trainer::Trainer(TrainerConfig config, TrainerHooks hooks)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(hooks))) {
  const auto& p = impl_->hooks.parallel;
  if (p.ranks < 1 || p.rank < 0 || p.rank >= p.ranks) {
    throw ConfigError("trainer: data-parallel rank " + std::to_string(p.rank) + " of " +
                      std::to_string(p.ranks) + ": expected 0 <= rank < ranks");
  }
  impl_->setup();
}

Trainer::~Trainer() = default;

TrainingSummary Trainer::run() { return impl_->run(); }
const TrainerConfig& Trainer::config() const { return impl_->config; }
const nn::Model& Trainer::model() const { return impl_->model; }
const SampleOrder& Trainer::order() const { return *impl_->order; }
std::int64_t Trainer::total_steps() const { return impl_->total_steps; }
std::int64_t Trainer::step() const { return impl_->state.step; }
const TrainerState& Trainer::state() const { return impl_->state; }

double Trainer::compute_gradient(const LoadedBatch& batch, nn::Gradients& gradients) {
  return impl_->compute_gradient(batch, gradients);
}

void Trainer::apply_step(const nn::Gradients& gradients, double loss) {
  impl_->apply_step(gradients, loss);
}

ValidationResult Trainer::validate_now() { return impl_->validate(); }

}  // namespace seegrasp::train
