#pragma once
// The perception stage (perception.hpp) as the episode runner's ObservationSource: the colour
// camera and a detector, or the exact silhouette with detection noise, between the simulated
// scene and the controller.
//
// What the camera sees of the world: the table plane (a plate in it is flush with its surface and
// drawn as table), the object as its shape (sphere, ellipsoid for the apple, cylinder, box) at its
// current pose, a pedestal under an object held in the air (a grey column from the table up to
// the object's underside), the episode's distractors (scenery) and its neighbours (clutter:
// simulated bodies, drawn where physics has them). Not the robot (docs/perception.md).
//
// Threading: one source per EpisodeRunner (per thread).
#include <cstdint>
#include <opencv2/core.hpp>

#include "seegrasp/eval/observation_source.hpp"
#include "seegrasp/eval/perception.hpp"
#include "seegrasp/sim/object_shape.hpp"

namespace seegrasp::eval {

struct EvalConfig;

class CameraSource final : public ObservationSource {
 public:
  // Throws what Perception's constructor throws.
  CameraSource(const PerceptionConfig& config, std::uint64_t seed);
  // The episode's look is drawn at its first frame, when the world holds the episode's scene.
  void begin_episode(std::uint64_t index) override;
  control::Observation observe(const sim::World& world) override;
  const cv::Mat& last_image() const override;
  const Perception& perception() const { return perception_; }

 private:
  Perception perception_;
  cv::Mat mask_;
  std::uint64_t index_ = 0;
  bool new_episode_ = true;
};

// The source an evaluation uses: ExactMaskSource for the exact camera and detector without noise,
// CameraSource (camera_source.hpp) otherwise. Throws what CameraSource's constructor throws.
std::unique_ptr<ObservationSource> make_observation_source(const EvalConfig& config);

}  // namespace seegrasp::eval
