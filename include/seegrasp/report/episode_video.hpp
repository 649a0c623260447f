#pragma once
// An MP4 of one episode at 25 frames per second, one frame per control tick:
//
//   +---------------------------+--------------+
//   | external view (simplified)| camera view  |   external: the arm as thick lines between its
//   | arm, virtual fingers,     | (mask, or the|   link frames, the ball, the table, the virtual
//   | ball, table               | colour frame)|   fingers at the grasp distance, from a fixed
//   |                           +--------------+   orthographic viewpoint (not a rendering of the
//   |                           | iconic input |   Panda's meshes); camera: the simulator's object
//   |                           | (network)    |   mask, or with the colour camera its frame, the
//   +---------------------------+--------------+   target disc outlined; iconic: what the
//   | t, status, command (mm/s), width, error  |   controller fed its policy
//   +------------------------------------------+
//
// Written with OpenCV's VideoWriter (FFmpeg backend: H.264 "avc1" when available, else MPEG-4
// Part 2 "mp4v") into a temporary file, then renamed (atomic).
#include <cstdint>
#include <filesystem>

#include "seegrasp/eval/episode_result.hpp"
#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::report {

// Runs episode `index` of `config` (as evaluate() would: same result) and writes its video to
// `path`. Throws ConfigError, FileError (cannot open a video writer or write the file),
// FormatError (model), Error (no start). Returns the episode (with its trace).
eval::EpisodeResult write_episode_video(const eval::EvalConfig& config, std::uint64_t index,
                                        const std::filesystem::path& path);

}  // namespace seegrasp::report
