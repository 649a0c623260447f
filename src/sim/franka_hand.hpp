#pragma once
// The Franka Hand's two prismatic fingers in Bullet, driven as the real hand is (private to
// seegrasp::sim; World owns one in physical mode).
//
// Each finger has a btMultiBodyJointMotor in velocity mode whose impulse per physics step is
// capped at force x dt, so a blocked finger presses with exactly that force; a gear constraint
// (ratio -1, with position correction) keeps the two fingers' positions equal, as the real hand's
// mechanism does, so the pads centre the object instead of drifting together; joint-limit
// constraints keep each finger in [lower, upper].
//   move(width, speed):  a first-order servo to the width, speed-limited, each finger's motor
//                        capped at HandConfig::move_force;
//   grasp(w, s, force):  closing at speed s with each motor capped at `force`; once the width
//                        has stopped changing (stall rule) the motors keep pushing, so the pads
//                        squeeze with `force` each for as long as the grasp lasts.
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>

#include <memory>

#include "seegrasp/sim/grasp_state.hpp"
#include "seegrasp/sim/physics_config.hpp"

namespace seegrasp::sim::detail {

class FrankaHand {
 public:
  // `left` and `right`: the Bullet link indices of the two finger joints (each opening along
  // its own axis, position = half the width), limits [lower, upper] m each. `dt`: the physics
  // step (s). Adds its constraints to `world`.
  FrankaHand(btMultiBodyDynamicsWorld& world, btMultiBody& body, int left, int right, double lower,
             double upper, const HandConfig& config, double dt);
  ~FrankaHand();
  FrankaHand(const FrankaHand&) = delete;
  FrankaHand& operator=(const FrankaHand&) = delete;

  // Fingers at `width` (clamped), at rest, no command.
  void reset(double width);
  void move(double width, double speed);
  void grasp(double width, double speed, double force);
  // Around each physics step: set the motors' targets; then read the fingers and update the
  // stall rule.
  void before_step();
  void after_step();

  const GripperState& state() const { return state_; }
  double width() const;

 private:
  btMultiBodyDynamicsWorld& world_;
  btMultiBody& body_;
  int left_, right_;
  double lower_, upper_;
  HandConfig config_;
  double dt_;
  std::unique_ptr<btMultiBodyJointMotor> left_motor_, right_motor_;
  std::unique_ptr<btMultiBodyGearConstraint> gear_;
  std::unique_ptr<btMultiBodyJointLimitConstraint> left_limit_, right_limit_;
  GripperState state_;
  double speed_ = 0.0;            // m/s of width, of the current command
  double grasp_direction_ = -1.0;  // -1 closing onto the object, +1 opening (an inside grasp)
  int still_steps_ = 0;
};

}  // namespace seegrasp::sim::detail
