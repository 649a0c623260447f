#include "franka_hand.hpp"

#include <algorithm>
#include <cmath>

namespace seegrasp::sim::detail {

FrankaHand::FrankaHand(btMultiBodyDynamicsWorld& world, btMultiBody& body, int left, int right,
                       double lower, double upper, const HandConfig& config, double dt)
    : world_(world),
      body_(body),
      left_(left),
      right_(right),
      lower_(lower),
      upper_(upper),
      config_(config),
      dt_(dt) {
  left_motor_ = std::make_unique<btMultiBodyJointMotor>(&body_, left_, 0, 0.0, 0.0);
  right_motor_ = std::make_unique<btMultiBodyJointMotor>(&body_, right_, 0, 0.0, 0.0);
  // q_left + ratio q_right held constant: ratio -1 makes the two openings equal, and the position
  // term pulls back any drift between them.
  gear_ = std::make_unique<btMultiBodyGearConstraint>(&body_, left_, &body_, right_,
                                                      btVector3(0, 0, 0), btVector3(0, 0, 0),
                                                      btMatrix3x3::getIdentity(),
                                                      btMatrix3x3::getIdentity());
  gear_->setGearRatio(-1.0);
  gear_->setErp(0.2);
  gear_->setRelativePositionTarget(0.0);
  left_limit_ = std::make_unique<btMultiBodyJointLimitConstraint>(&body_, left_, lower_, upper_);
  right_limit_ = std::make_unique<btMultiBodyJointLimitConstraint>(&body_, right_, lower_, upper_);
  world_.addMultiBodyConstraint(left_motor_.get());
  world_.addMultiBodyConstraint(right_motor_.get());
  world_.addMultiBodyConstraint(gear_.get());
  world_.addMultiBodyConstraint(left_limit_.get());
  world_.addMultiBodyConstraint(right_limit_.get());
}

FrankaHand::~FrankaHand() {
  world_.removeMultiBodyConstraint(right_limit_.get());
  world_.removeMultiBodyConstraint(left_limit_.get());
  world_.removeMultiBodyConstraint(gear_.get());
  world_.removeMultiBodyConstraint(right_motor_.get());
  world_.removeMultiBodyConstraint(left_motor_.get());
}

double FrankaHand::width() const {
  return body_.getJointPos(left_) + body_.getJointPos(right_);
}

void FrankaHand::reset(double width) {
  const double each = std::clamp(0.5 * width, lower_, upper_);
  body_.setJointPos(left_, each);
  body_.setJointPos(right_, each);
  body_.setJointVel(left_, 0.0);
  body_.setJointVel(right_, 0.0);
  state_ = GripperState{};
  state_.width = state_.target_width = 2.0 * each;
  speed_ = 0.0;
  still_steps_ = 0;
}

void FrankaHand::move(double width, double speed) {
  state_.action = GripperState::Action::Moving;
  state_.target_width = std::clamp(width, 2.0 * lower_, 2.0 * upper_);
  state_.force = 0.0;
  state_.stopped = state_.grasped = false;
  speed_ = std::clamp(speed, 0.0, config_.max_speed);
  still_steps_ = 0;
}

void FrankaHand::grasp(double width, double speed, double force) {
  state_.action = GripperState::Action::Grasping;
  state_.target_width = std::clamp(width, 2.0 * lower_, 2.0 * upper_);
  state_.force = std::clamp(force, 0.0, config_.max_force);
  state_.stopped = state_.grasped = false;
  speed_ = std::clamp(speed, 0.0, config_.max_speed);
  // Closing onto the object, unless the target lies beyond the fingers by more than the grasp's
  // tolerance (an inside grasp, opening against a ring). Fingers already at the object's width
  // (a synergistic controller closed them there) squeeze from where they are.
  grasp_direction_ = state_.target_width > this->width() + config_.epsilon_outer ? 1.0 : -1.0;
  still_steps_ = 0;
}

void FrankaHand::before_step() {
  double width_velocity = 0.0, force = 0.0;
  switch (state_.action) {
    case GripperState::Action::Idle:
      // Hold the width with the move force (a real hand's fingers do not fall open).
      width_velocity = (state_.target_width - width()) / config_.move_time_constant;
      width_velocity = std::clamp(width_velocity, -config_.max_speed, config_.max_speed);
      force = config_.move_force;
      break;
    case GripperState::Action::Moving:
      width_velocity = (state_.target_width - width()) / config_.move_time_constant;
      width_velocity = std::clamp(width_velocity, -speed_, speed_);
      force = config_.move_force;
      break;
    case GripperState::Action::Grasping:
      if (state_.stopped) {
        // The squeeze: each finger is pushed with exactly `force` as an applied joint force, which
        // the dynamics resolve exactly. (A velocity motor capped at force x dt would only reach
        // it after the iterative solver converged: measured 5.6 N of 20 with 30 iterations.)
        left_motor_->setMaxAppliedImpulse(0.0);
        right_motor_->setMaxAppliedImpulse(0.0);
        body_.addJointTorque(left_, grasp_direction_ * state_.force);
        body_.addJointTorque(right_, grasp_direction_ * state_.force);
        return;
      }
      // Closing (or opening, for an inside grasp) at the grasp speed, each motor capped at the
      // grasp force until the fingers stop.
      width_velocity = grasp_direction_ * speed_;
      force = state_.force;
      break;
  }
  // Each finger opens by half the width's change; its motor presses with at most `force`.
  left_motor_->setVelocityTarget(0.5 * width_velocity, 1.0);
  right_motor_->setVelocityTarget(0.5 * width_velocity, 1.0);
  left_motor_->setMaxAppliedImpulse(force * dt_);
  right_motor_->setMaxAppliedImpulse(force * dt_);
}

void FrankaHand::after_step() {

  const double w = width();
  state_.width_speed = body_.getJointVel(left_) + body_.getJointVel(right_);
  state_.width = w;
  if (state_.action != GripperState::Action::Grasping || state_.stopped) return;
  still_steps_ = std::abs(state_.width_speed) <= config_.stall_speed ? still_steps_ + 1 : 0;
  if (still_steps_ >= config_.stall_steps) {
    state_.stopped = true;
    state_.grasped = w > state_.target_width - config_.epsilon_inner &&
                     w < state_.target_width + config_.epsilon_outer;
  }
}

}  // namespace seegrasp::sim::detail
