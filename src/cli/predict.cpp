// `seegrasp predict`: the network on one image pair, read from PNG or JPEG files with OpenCV.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "command.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace seegrasp::cli {
namespace {

struct PredictOptions {
  std::filesystem::path model, current, target;
  int threads = 0;
};

// Converts a decoded 8-bit image to the model's pixel format (OpenCV decodes to BGR). `size` 0
// accepts any size (the model does not record one).
cv::Mat to_model_format(const cv::Mat& raw, const std::filesystem::path& path,
                        nn::PixelFormat format, int size) {
  const std::string name = path.string();
  if (size != 0 && (raw.rows != size || raw.cols != size)) {
    throw FormatError(name + ": image is " + std::to_string(raw.cols) + "x" +
                      std::to_string(raw.rows) + ", expected " + std::to_string(size) + "x" +
                      std::to_string(size) + " (the model's input size)");
  }
  if (raw.depth() != CV_8U) {
    throw FormatError(name + ": image has " + std::to_string(raw.elemSize1() * 8) +
                      "-bit samples, expected 8-bit");
  }
  cv::Mat out;
  const int channels = raw.channels();
  if (format == nn::PixelFormat::Gray) {
    if (channels == 1)
      out = raw;
    else
      cv::cvtColor(raw, out, channels == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  } else {
    if (channels == 1)
      cv::cvtColor(raw, out, cv::COLOR_GRAY2RGB);
    else
      cv::cvtColor(raw, out, channels == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  }
  return out;
}

nn::ImageView view(const cv::Mat& m) {
  return {m.data, m.rows, m.cols, m.channels(), static_cast<std::ptrdiff_t>(m.step)};
}

void run_predict(const PredictOptions& o) {
  // The input size comes from the model's metadata or, for a PyTorch-written file, from the
  // current image (and the target must match it).
  // Read like every image file (vision/image_io.hpp): the header's size is checked before
  // decoding, and no side may exceed the largest model input.
  const cv::Mat current_raw = vision::read_image_unchanged(o.current, nn::kMaxInputSize);
  const cv::Mat target_raw = vision::read_image_unchanged(o.target, nn::kMaxInputSize);
  const nn::Model model = nn::load_model(o.model, {.input_size = current_raw.cols});
  const int size = model.architecture.input_size;
  const auto format = model.architecture.pixel_format;
  if (current_raw.rows != current_raw.cols) {
    throw FormatError(o.current.string() + ": image is " + std::to_string(current_raw.cols) +
                      "x" + std::to_string(current_raw.rows) + ", expected a square image of " +
                      std::to_string(size) + "x" + std::to_string(size));
  }
  const cv::Mat current = to_model_format(current_raw, o.current, format, size);
  const cv::Mat target = to_model_format(target_raw, o.target, format, size);
  nn::InferenceSession session(model, {.threads = o.threads});
  session.set_target(view(target), o.target.string());
  const nn::RawOutput raw = session.predict(view(current), o.current.string());
  nlohmann::json out;
  const std::span<const float> all = session.last_outputs();
  out["raw"] = std::vector<float>(all.begin(), all.end());
  if (model.label_normalization) {
    const auto c = model.label_normalization->to_physical(raw);
    out["command"] = {{"vx", c[0]}, {"vy", c[1]}, {"vz", c[2]}, {"width", c[3]}};
    if (model.architecture.yaw_output) {
      out["command"]["yaw_rate"] = model.label_normalization->yaw_to_physical(all[nn::kYawOutput]);
    }
  }
  std::cout << out.dump() << "\n";
}

}  // namespace

void add_predict_command(CLI::App& app) {
  auto options = std::make_shared<PredictOptions>();
  auto* cmd = app.add_subcommand(
      "predict",
      "Run the network on one image pair and print JSON: {\"raw\": [vx, vy, vz, width]} (the 4 "
      "normalised outputs, a fifth, yaw_rate, for a model that turns the hand) and, when the "
      "model records its label normalisation, \"command\": {vx, vy, vz in m/s (camera frame), "
      "width in the dataset's unit, and yaw_rate in rad/s about the optical axis for such a "
      "model}. Images must have the model's input size; they are converted to its pixel format "
      "(gray or RGB).");
  cmd->add_option("--model", options->model, "Model file (.safetensors)")->required();
  cmd->add_option("--current", options->current,
                  "Current camera image (PNG or JPEG, 8-bit, at most 64 MB, complete; its "
                  "header's size is checked before decoding)")
      ->required();
  cmd->add_option("--target", options->target, "Target image (PNG or JPEG, 8-bit)")->required();
  cmd->add_option("--threads", options->threads, "OpenMP threads; 0 = all cores")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  cmd->callback([options] { run_predict(*options); });
}

}  // namespace seegrasp::cli
