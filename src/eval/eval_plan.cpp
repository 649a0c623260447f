#include "seegrasp/eval/eval_plan.hpp"

#include <algorithm>

#include "seegrasp/core/error.hpp"

namespace seegrasp::eval {
namespace {

void check_controllers(const EvalRequest& r) {
  if (r.controllers.empty()) throw ConfigError("EvalRequest.controllers: expected one or more");
  for (std::size_t i = 0; i < r.controllers.size(); ++i) {
    const ControllerKind k = r.controllers[i];
    if (std::find(r.controllers.begin() + static_cast<std::ptrdiff_t>(i) + 1, r.controllers.end(),
                  k) != r.controllers.end()) {
      throw ConfigError("EvalRequest.controllers: " + std::string(controller_name(k)) +
                        " is named twice");
    }
    if (k == ControllerKind::Policy && r.base.model.empty()) {
      throw ConfigError("EvalRequest: the policy controller needs a model file (EvalConfig.model)");
    }
  }
}

std::string swept(const EvalRequest& r) {
  const int several = (r.tilt_deg.size() > 1) + (r.target_speed.size() > 1) +
                      (r.noise_scale.size() > 1);
  if (r.tilt_deg.empty() || r.target_speed.empty() || r.noise_scale.empty()) {
    throw ConfigError("EvalRequest: tilt_deg, target_speed and noise_scale need a value each");
  }
  if (several > 1) {
    throw ConfigError("EvalRequest: tilt_deg, target_speed and noise_scale: sweep one at a time");
  }
  if (r.noise_scale.size() > 1 && !r.base.perception.noise.any()) {
    throw ConfigError("EvalRequest.noise_scale sweeps the detection noise, and there is none "
                      "(EvalConfig.perception.noise)");
  }
  if (r.target_speed.size() > 1) return "target_speed";
  if (r.noise_scale.size() > 1) return "noise_scale";
  if (r.tilt_deg.size() > 1) return "tilt_deg";
  return {};
}

}  // namespace

EvalPlan plan_evaluation(const EvalRequest& request) {
  check_controllers(request);
  EvalPlan plan;
  plan.controllers = request.controllers;
  plan.sweep_parameter = swept(request);
  plan.points.resize(request.controllers.size());
  for (std::size_t k = 0; k < request.controllers.size(); ++k) {
    for (const double tilt : request.tilt_deg) {
      for (const double speed : request.target_speed) {
        for (const double scale : request.noise_scale) {
          EvalConfig c = request.base;
          c.controller = request.controllers[k];
          c.tilt_deg = tilt;
          c.target_speed = speed;
          c.perception.noise_scale = scale;
          c.validate();  // every point, before any work
          plan.points[k].push_back(c);
        }
      }
    }
  }
  return plan;
}

}  // namespace seegrasp::eval
