#pragma once
// What `seegrasp eval` (and any program comparing controllers) runs: one or several controllers on
// the same episodes, at one point or along a sweep of one parameter. The rules of combining them
// live here, not in the command line: each controller once, a policy only with a model, one
// parameter swept at a time, a noise sweep only over a noise that is there; every point validated
// before any episode runs.
//
//   eval::EvalRequest request;
//   request.base = config;                                         // eval_config.hpp
//   request.controllers = {ControllerKind::Policy, ControllerKind::Ibvs};
//   request.tilt_deg = {0, 15, 30};                                // a sweep
//   const eval::EvalPlan plan = eval::plan_evaluation(request);
//   for (auto& per_controller : plan.points) for (auto& c : per_controller) evaluate(c);
#include <string>
#include <vector>

#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::eval {

struct EvalRequest {
  EvalConfig base;                           // everything but what is listed below
  std::vector<ControllerKind> controllers;   // >= 1, each at most once
  // The swept values (one value: no sweep). At most one of them may hold several.
  std::vector<double> tilt_deg = {0.0};
  std::vector<double> target_speed = {EvalConfig{}.target_speed};
  std::vector<double> noise_scale = {1.0};
};

struct EvalPlan {
  std::vector<ControllerKind> controllers;
  // "tilt_deg", "target_speed" or "noise_scale" (sweep_value, evaluation.hpp); empty when
  // nothing is swept.
  std::string sweep_parameter;
  std::vector<std::vector<EvalConfig>> points;  // [controller][sweep point], each validated
  bool sweep() const { return !sweep_parameter.empty(); }
};

// Throws ConfigError naming the rule a request breaks, or the first point's invalid field.
EvalPlan plan_evaluation(const EvalRequest& request);

}  // namespace seegrasp::eval
