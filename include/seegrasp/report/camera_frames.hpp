#pragma once
// What the colour camera saw in one episode, as PNGs a person can look at: every 5th control
// tick, the camera frame (enlarged 4x, nearest neighbour) with the object's exact silhouette
// outlined in magenta and the controller's detection -- the disc of its iconic input mapped back
// into the frame -- in yellow, beside that iconic input.
//
//   DIR/frame_0000.png, frame_0005.png, ...   (tick number)
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::report {

// Runs episode `index` of `config` (as evaluate() would) and writes its frames into `folder`
// (created). Returns how many were written. Throws ConfigError if the configuration has no
// colour camera, FileError (cannot write), FormatError (model), Error (no start).
std::size_t write_camera_frames(const eval::EvalConfig& config, std::uint64_t index,
                                const std::filesystem::path& folder, int every = 5);

}  // namespace seegrasp::report
