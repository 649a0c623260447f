#pragma once
// Where the simulated scene becomes the controller's observation: the camera and the detector
// between the simulator and control::Observation. The episode runner calls observe() once per
// control tick, after the arm moved during the previous tick, and hands the result to
// Controller::tick; nothing else of the scene reaches the controller.
//
// ExactMaskSource: the object's exact anti-aliased silhouette (World::render_object_mask) read as
// a coverage mask, i.e. a perfect segmentation. CameraSource (camera_source.hpp): the rendered
// colour camera and a real detector, or the exact mask, with detection noise.
//
// Threading: one source per EpisodeRunner (per thread).
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "seegrasp/control/observation.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::eval {


class ObservationSource {
 public:
  virtual ~ObservationSource() = default;
  // A new episode `index` starts (the world is reset, the object placed): per-episode state such
  // as a noise stream or a tracker starts over here, from (configuration, index) only.
  virtual void begin_episode(std::uint64_t index) { (void)index; }
  // What the camera and detector make of the world's current state. Never throws on data: no
  // detection is Observation::none(), unusable data an Invalid observation.
  virtual control::Observation observe(const sim::World& world) = 0;
  // The camera image behind the last observation (CV_8UC1 mask or CV_8UC3 BGR frame at the
  // camera's resolution), for figures and the episode video.
  virtual const cv::Mat& last_image() const = 0;
};

// The exact silhouette as a coverage mask.
class ExactMaskSource final : public ObservationSource {
 public:
  control::Observation observe(const sim::World& world) override;
  const cv::Mat& last_image() const override { return mask_; }

 private:
  cv::Mat mask_;
};


}  // namespace seegrasp::eval
