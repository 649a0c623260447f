#pragma once
// The on-disk layout of a seegrasp dataset (robomimic's HDF5 layout, docs/dataset.md):
//
//   /data                      attrs: format="seegrasp-dataset", version=1, total, env_args,
//                                     action_names[4], action_min[4], action_max[4]
//   /data/demo_<i>             attrs: num_samples, ball_radius (m)
//     obs/current_image        uint8   (N, H, W, C)   C = 3 (RGB) or 1 (gray)
//     target_image             uint8   (H, W, C)
//     actions                  float32 (N, 4)   [vx, vy, vz, width] normalised to [0, 1]
//     yaw_action               float32 (N,)     the yaw rate about the optical axis, normalised
//                                               to [0, 1] over +-yaw_rate_limit; only in a
//                                               dataset with /data attr yaw_rate_limit (rad/s),
//                                               and then in every demo
//     states/joint_positions   float64 (N, 7)   rad
//     states/tcp_pose          float64 (N, 7)   base frame, [x, y, z, qx, qy, qz, qw] (m)
//     states/camera_pose       float64 (N, 7)   base frame, same convention
//     states/ball_position     float64 (N, 3)   base frame (m)
//     states/command           float64 (N, 4)   [vx, vy, vz] m/s camera frame, width m
//     states/time              float64 (N,)     s
//   /mask/train, /mask/valid   fixed-length strings: demo names, split by demonstration
//
// The names and sizes below are the single source of truth for the writer, the reader and tests.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace seegrasp::dataset {

inline constexpr std::string_view kFormat = "seegrasp-dataset";
inline constexpr std::int64_t kVersion = 1;

inline constexpr std::size_t kActionDim = 4;        // [vx, vy, vz, width]
inline constexpr std::size_t kJointDim = 7;         // Panda arm joints
inline constexpr std::size_t kPoseDim = 7;          // [x, y, z, qx, qy, qz, qw]
inline constexpr std::size_t kBallPositionDim = 3;  // [x, y, z]
inline constexpr std::size_t kCommandDim = 4;       // [vx, vy, vz, width]

// Object names relative to /data/demo_<i>.
inline constexpr std::string_view kCurrentImage = "obs/current_image";
inline constexpr std::string_view kTargetImage = "target_image";
inline constexpr std::string_view kActions = "actions";
inline constexpr std::string_view kYawActions = "yaw_action";
inline constexpr std::string_view kJointPositions = "states/joint_positions";
inline constexpr std::string_view kTcpPose = "states/tcp_pose";
inline constexpr std::string_view kCameraPose = "states/camera_pose";
inline constexpr std::string_view kBallPosition = "states/ball_position";
inline constexpr std::string_view kCommand = "states/command";
inline constexpr std::string_view kTime = "states/time";

// The two splits every dataset has, under /mask.
inline constexpr std::string_view kTrainSplit = "train";
inline constexpr std::string_view kValidSplit = "valid";

// Image geometry shared by every image of a dataset: row-major H×W×C bytes, RGB order for C = 3.
struct ImageFormat {
  int height = 0;    // pixels
  int width = 0;     // pixels
  int channels = 0;  // 1 (gray) or 3 (RGB)

  std::size_t bytes() const {
    return static_cast<std::size_t>(height) * static_cast<std::size_t>(width) *
           static_cast<std::size_t>(channels);
  }
  bool operator==(const ImageFormat&) const = default;
};

// "demo_<index>", the name of demonstration `index` under /data.
std::string demo_name(std::uint64_t index);

// The index of a canonical demo name ("demo_17" -> 17); nullopt for anything else ("demo_017",
// "demo_", "demo_-1", "foo", an index above 2^32 - 1).
std::optional<std::uint32_t> parse_demo_name(std::string_view name);

}  // namespace seegrasp::dataset
