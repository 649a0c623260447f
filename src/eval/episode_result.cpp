#include "seegrasp/eval/episode_result.hpp"

namespace seegrasp::eval {

const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::Lifted:
      return "lifted";
    case Outcome::Knocked:
      return "knocked";
    case Outcome::Slipped:
      return "slipped";
    case Outcome::Missed:
      return "missed";
    case Outcome::Grasped:
      return "grasped";
    case Outcome::GraspedTracking:
      return "grasped while tracking";
    case Outcome::TableCollision:
      return "fingers in table";
    case Outcome::CollisionReflex:
      return "collision reflex";
    case Outcome::ConvergedOffTarget:
      return "converged off target";
    case Outcome::LostTarget:
      return "lost target";
    case Outcome::Timeout:
      return "timeout";
    case Outcome::Standstill:
      return "standstill";
    case Outcome::StartFailed:
      return "start unreachable";
  }
  return "?";
}

const char* to_string(EpisodePhase phase) {
  switch (phase) {
    case EpisodePhase::Approach:
      return "approach";
    case EpisodePhase::Grasp:
      return "grasp";
    case EpisodePhase::Lift:
      return "lift";
    case EpisodePhase::Hold:
      return "hold";
  }
  return "?";
}

}  // namespace seegrasp::eval
