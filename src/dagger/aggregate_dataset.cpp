#include "seegrasp/dagger/aggregate_dataset.hpp"

#include <nlohmann/json.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/writer.hpp"

namespace seegrasp::dagger {

namespace {

using Json = nlohmann::ordered_json;

Json parse_object(const std::string& text, const std::string& name, const char* what) {
  check_json_nesting(text, name + ": " + what);
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    throw FormatError(name + ": " + what + " is not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw FormatError(name + ": " + what + " is not a JSON object");
  return j;
}

}  // namespace

struct AggregateDataset::Impl {
  AggregateOptions options;
  dataset::ImageFormat image;
  std::string env_args;
  std::vector<std::uint8_t> target;
  std::size_t first_new = 0;
  std::size_t next = 0;
  std::vector<std::size_t> previous_valid;
  std::unique_ptr<dataset::Writer> writer;
};

AggregateDataset::AggregateDataset(const std::filesystem::path& previous,
                                   const std::filesystem::path& out,
                                   const AggregateOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (!(options.valid_fraction >= 0.0 && options.valid_fraction < 1.0)) {
    throw ConfigError("AggregateOptions.valid_fraction = " +
                      std::to_string(options.valid_fraction) + ": expected a fraction in [0, 1)");
  }
  if (options.compression_threads < 1) {
    throw ConfigError("AggregateOptions.compression_threads = " +
                      std::to_string(options.compression_threads) + ": expected >= 1");
  }
  const Json record = parse_object(options.round_record, "AggregateOptions", "round_record");
  const dataset::Reader reader(previous);
  m.image = reader.image_format();

  Json env = parse_object(reader.env_args(), reader.name(), "/data attribute env_args");
  if (!env["dagger"].is_object()) env["dagger"] = Json::object();
  Json& rounds = env["dagger"]["rounds"];
  if (!rounds.is_array()) rounds = Json::array();
  m.first_new = reader.demos().size();
  Json r = record;
  r["first_demo"] = m.first_new;
  rounds.push_back(r);
  m.env_args = env.dump();

  dataset::WriterConfig wc;
  wc.image = m.image;
  wc.action_names = reader.action_names();
  wc.action_min.assign(reader.action_min().begin(), reader.action_min().end());
  wc.action_max.assign(reader.action_max().begin(), reader.action_max().end());
  wc.env_args = m.env_args;
  // A dataset of the turning expert keeps its yaw labels; the rollouts must then carry them too
  // (the writer refuses a demo without).
  wc.yaw_rate_limit = reader.yaw_rate_limit();
  wc.compression_threads = options.compression_threads;
  m.writer = std::make_unique<dataset::Writer>(out, wc);

  // Copy the previous file demo by demo, renumbered in file order.
  const std::vector<std::uint32_t>& valid = reader.split(dataset::kValidSplit);
  std::vector<bool> is_valid;
  for (std::uint32_t v : valid) {
    if (v >= is_valid.size()) is_valid.resize(std::size_t{v} + 1, false);
    is_valid[v] = true;
  }
  const std::size_t bytes = m.image.bytes();
  bool shared = true;
  std::vector<dataset::SampleRef> refs;
  for (const dataset::DemoInfo& info : reader.demos()) {
    dataset::Demo demo;
    demo.num_samples = info.num_samples;
    demo.ball_radius = info.ball_radius;
    refs.resize(info.num_samples);
    for (std::uint32_t k = 0; k < info.num_samples; ++k) refs[k] = {info.demo, k};
    demo.current_images.resize(info.num_samples * bytes);
    demo.actions.resize(info.num_samples * dataset::kActionDim);
    reader.read_samples(refs, demo.current_images, demo.actions);
    demo.target_image.resize(bytes);
    reader.read_target_image(info.demo, demo.target_image);
    demo.states = reader.read_states(info.demo);
    const std::span<const float> yaw = reader.yaw_actions(info.demo);
    demo.yaw_actions.assign(yaw.begin(), yaw.end());
    if (m.next == 0) {
      m.target = demo.target_image;
    } else if (shared && demo.target_image != m.target) {
      shared = false;
    }
    if (info.demo < is_valid.size() && is_valid[info.demo]) m.previous_valid.push_back(m.next);
    m.writer->add_demo(m.next++, std::move(demo));
  }
  if (!shared) m.target.clear();
}

AggregateDataset::~AggregateDataset() = default;

dataset::ImageFormat AggregateDataset::image_format() const { return impl_->image; }
std::size_t AggregateDataset::next_index() const { return impl_->next; }
std::size_t AggregateDataset::first_new_demo() const { return impl_->first_new; }
const std::vector<std::uint8_t>& AggregateDataset::shared_target() const { return impl_->target; }

void AggregateDataset::add(dataset::Demo&& demo) {
  impl_->writer->add_demo(impl_->next++, std::move(demo));
}

void AggregateDataset::finish() {
  Impl& m = *impl_;
  const std::size_t added = m.next - m.first_new;
  if (added == 0) {
    throw Error(m.writer->path().string() +
                ": this round recorded no demonstration: nothing to "
                "append to the dataset");
  }
  std::vector<std::size_t> valid = m.previous_valid;
  for (std::size_t v :
       dataset::choose_valid_demos(added, m.options.valid_fraction, m.options.split_seed)) {
    valid.push_back(m.first_new + v);
  }
  m.writer->finish(valid);
}

std::vector<std::string> recorded_rounds(const std::string& env_args, const std::string& name) {
  const Json env = parse_object(env_args, name, "/data attribute env_args");
  std::vector<std::string> out;
  const auto d = env.find("dagger");
  if (d == env.end() || !d->is_object()) return out;
  const auto r = d->find("rounds");
  if (r == d->end() || !r->is_array()) return out;
  for (const Json& x : *r) out.push_back(x.dump());
  return out;
}

}  // namespace seegrasp::dagger
