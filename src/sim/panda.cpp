#include "seegrasp/sim/panda.hpp"

#include <cstdlib>
#include <numbers>

#include "seegrasp/sim/robot_description.hpp"

#ifndef SEEGRASP_INSTALL_DATA_DIR
#define SEEGRASP_INSTALL_DATA_DIR ""
#endif
#ifndef SEEGRASP_SOURCE_DATA_DIR
#define SEEGRASP_SOURCE_DATA_DIR ""
#endif

namespace seegrasp::sim::panda {

std::filesystem::path urdf_path() {
  constexpr const char* kFile = "franka_panda.urdf";
  if (const char* dir = std::getenv("SEEGRASP_DATA_DIR"); dir != nullptr && *dir != '\0') {
    return std::filesystem::path(dir) / kFile;
  }
  const std::filesystem::path installed = std::filesystem::path(SEEGRASP_INSTALL_DATA_DIR) / kFile;
  std::error_code ec;
  if (std::filesystem::is_regular_file(installed, ec)) return installed;
  return std::filesystem::path(SEEGRASP_SOURCE_DATA_DIR) / kFile;
}

RobotDescription load() { return RobotDescription::load_file(urdf_path()); }

Eigen::VectorXd start_configuration() {
  constexpr double pi = std::numbers::pi;
  Eigen::VectorXd q(7);
  q << 0.0, -pi / 4, 0.0, -3 * pi / 4, 0.0, pi / 2, pi / 4;
  return q;
}

}  // namespace seegrasp::sim::panda
