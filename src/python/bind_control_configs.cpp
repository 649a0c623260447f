// The control module's configuration as Python classes (config_class.hpp): one attribute per
// field, with the field's unit and range as its docstring.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "config_class.hpp"
#include "seegrasp/control/controller_config.hpp"
#include "seegrasp/nn/head_precision.hpp"

namespace py = pybind11;

namespace seegrasp::python {

void bind_control_configs(py::module_& m) {
  using control::ControllerConfig;
  ConfigClass<ControllerConfig>(
      m, "ControllerConfig",
      "The limits and settings of the Controller, the CommandFilter and the AsyncController "
      "(SI units: m, m/s, m/s^2, m/s^3, s); keyword construction, e.g. "
      "ControllerConfig(max_speed=0.1, object_width=0.06). docs/integration.md explains the "
      "defaults.")
      .field("max_speed", &ControllerConfig::max_speed,
             "m/s, > 0: whole-vector saturation of the velocity (direction kept)")
      .field("max_accel", &ControllerConfig::max_accel, "m/s^2, > 0: on the acceleration's norm")
      .field("max_jerk", &ControllerConfig::max_jerk, "m/s^3, > 0: on the jerk's norm")
      .field("max_yaw_rate", &ControllerConfig::max_yaw_rate,
             "rad/s, > 0: the yaw rate about the optical axis")
      .field("max_yaw_accel", &ControllerConfig::max_yaw_accel, "rad/s^2, > 0")
      .field("max_yaw_jerk", &ControllerConfig::max_yaw_jerk, "rad/s^3, > 0")
      .field("stop_yaw_rate", &ControllerConfig::stop_yaw_rate,
             "rad/s, >= 0 and < max_yaw_rate: convergence waits for the yaw rate to be at most this")
      .field("stop_speed", &ControllerConfig::stop_speed,
             "m/s, >= 0 and < max_speed: a network speed below it latches Converged; 0 never")
      .field("object_width", &ControllerConfig::object_width,
             "m, in [0, max_width]: what the gripper closes to (the object's width)")
      .field("max_width", &ControllerConfig::max_width,
             "m, > 0 or None: the opening the width output's 1 stands for; None = the model's")
      .field("max_width_speed", &ControllerConfig::max_width_speed,
             "m/s, > 0: rate limit of the commanded width")
      .field("stale_after_s", &ControllerConfig::stale_after_s,
             "s, 0 (off) or > period_s: an older command ramps to zero (CommandFilter, "
             "AsyncController)")
      .field("period_s", &ControllerConfig::period_s, "s, > 0: the nominal control period (25 Hz)")
      .field("camera_fov_deg", &ControllerConfig::camera_fov_deg,
             "deg, in (0, 180) or None: your camera's FOV, read for per-camera-target models "
             "only (None: the middle of the model's range)")
      .field("inference_threads", &ControllerConfig::inference_threads,
             "in [0, 256]: threads of the network's forward pass; 0 = one per core")
      .enum_field("head_precision", &ControllerConfig::head_precision, nn::head_precision_name,
                  nn::parse_head_precision,
                  "\"f32\", \"bf16\" or \"int8\": how the network head's weights are stored")
      .finish();
}

}  // namespace seegrasp::python
