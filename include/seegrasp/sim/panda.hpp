#pragma once
// The Franka Emika Panda as shipped in data/franka_panda.urdf: where the file is, the names the
// rest of the library uses, and reference configurations.
#include <Eigen/Core>
#include <filesystem>

namespace seegrasp::sim {
class RobotDescription;
}

namespace seegrasp::sim::panda {

inline constexpr const char* kBaseLink = "panda_link0";
inline constexpr const char* kFlangeLink = "panda_link8";
inline constexpr const char* kHandLink = "panda_hand";
inline constexpr const char* kTcpLink = "panda_hand_tcp";   // between the fingertips
inline constexpr const char* kCameraLink = "panda_camera";  // the eye-in-hand camera's frame
inline constexpr const char* kFingerJoint = "panda_finger_joint1";  // the other finger mimics it
inline constexpr double kMaxGripperWidth = 0.08;  // m, both fingers open (0.04 m each)

// The URDF's path: $SEEGRASP_DATA_DIR/franka_panda.urdf if that variable is set, else the
// installed share/seegrasp/franka_panda.urdf if it exists, else the source tree's data/.
std::filesystem::path urdf_path();

// RobotDescription::load_file(urdf_path()); same throws.
RobotDescription load();

// (0, -pi/4, 0, -3 pi/4, 0, pi/2, pi/4) rad: the libfranka examples' start pose. The TCP is at
// (0.3069, 0, 0.4869) m with rotation diag(1, -1, -1): the camera looks straight down.
Eigen::VectorXd start_configuration();

}  // namespace seegrasp::sim::panda
