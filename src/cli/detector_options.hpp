#pragma once
// The ONNX detector's settings on the command line, one definition for every subcommand that
// takes --detector onnx:PATH (servo, eval).
#include <CLI/CLI.hpp>

#include "seegrasp/vision_dnn/onnx_detector.hpp"

namespace seegrasp::cli {

// --detector-input, --detector-score, --detector-nms and --detector-class into `onnx`, whose
// values are the defaults shown (its model comes from --detector).
inline void add_onnx_detector_options(CLI::App* cmd, vision_dnn::OnnxDetectorConfig& onnx) {
  cmd->add_option("--detector-input", onnx.input_size,
                  "ONNX model's square input side, px (default 640)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--detector-score", onnx.score_threshold, "ONNX score threshold (default 0.25)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--detector-nms", onnx.nms_threshold,
                  "ONNX non-maximum suppression IoU threshold (default 0.45)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--detector-class", onnx.class_id, "ONNX class to keep (default -1: any class)")
      ->check(CLI::Range(-1, 100000));
}

}  // namespace seegrasp::cli
