#pragma once
// The errors a real detector makes, applied to a detection on its way to the iconic image: the one
// noise model for training data (seegrasp generate), closed-loop evaluation (seegrasp eval) and
// any other rollout that wants imperfect detections.
//
//   exact or detected circle (source-image px)
//     -> occlusion   a band cut off the top or bottom of the object (the fingers enter the view
//                    along the camera's y axis): the visible part's centroid and equal-area circle
//     -> jitter      the centre shifted (px) and the radius scaled (bias + jitter), as shadows,
//                    highlights and segmentation edges do
//     -> box         the detector reports a bounding box of the visible part, each edge off a
//                    little; its circle is vision::circle_from_box's
//     -> dropout     no detection this frame
//     -> false       a spurious detection elsewhere in the image (a distractor, a reflection)
//     -> latency     the result reaches the controller `latency_frames` frames later
//
// Every step works on the circle alone (the occluded disc's area and centroid are computed
// exactly, not by clearing mask rows), so the same model applies to a mask, a box or a circle
// and needs no image. Lengths are in pixels of the source (camera) image the detection is in.
//
// Randomness: every draw comes from the caller's Rng, in a fixed order per frame, and only for
// the parts that are enabled: with DetectionNoiseConfig{} (all off) the detection passes through
// unchanged and nothing is drawn.
// Threading: a DetectionNoise holds the latency line of one camera stream: one per stream.
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/vision/circle.hpp"

namespace seegrasp::vision {

struct DetectionNoiseConfig {
  // Centre and size errors, applied to a frame with jitter_probability.
  double jitter_probability = 1.0;  // per frame, in [0, 1]
  double centre_jitter_px = 0.0;    // px, standard deviation of the shift along x and along y
  double size_bias = 0.0;           // relative radius error, in [-0.5, 0.5] (-0.05: 5 % small)
  double size_jitter = 0.0;         // standard deviation of the relative radius error, [0, 0.5]
  // Finger occlusion: a band of up to occlusion_max_fraction of the object's height is cut off
  // the top or the bottom (equally likely).
  double occlusion_probability = 0.0;   // per frame, in [0, 1]
  double occlusion_max_fraction = 0.3;  // in [0, 1)
  // A box detector's output instead of a segmentation: the box around the visible part, each of
  // its four edges moved by a normal draw of box_edge_jitter_px.
  double box_probability = 0.0;     // per frame, in [0, 1]
  double box_edge_jitter_px = 0.0;  // px, >= 0
  // Frame failures.
  double dropout_rate = 0.0;          // per frame, in [0, 1]: no detection
  double false_detection_rate = 0.0;  // per frame, in [0, 1]: a random circle instead
  // The random circle's radius, as a fraction of the image side, uniform in this range.
  double false_radius_min = 0.03, false_radius_max = 0.25;  // in (0, 1], min <= max
  int latency_frames = 0;  // frames the detection arrives late, in [0, 100]

  // All off: the detection passes through unchanged (the default).
  static DetectionNoiseConfig none() { return {}; }
  // The generator's default for training data, at the quick preset's 96 px camera: a jittered
  // half of the frames (0.3 px, 2 % radius), a finger band on one in ten, a box on one in five.
  static DetectionNoiseConfig training_default();
  // Heavier training noise: training_default() with every frame jittered, 2 px of centre jitter
  // and 5 % size jitter (what a real detector's box does at 96 px). No dropouts or latency: the
  // controller brakes on a missing detection instead of seeing a black image, so those are an
  // evaluation's business, not the training images'. The robust-training recipe used it once
  // and dropped it: the quick model trained on it grasped 18-26 points less often at every FOV,
  // and training_default() already survives the evaluation's detector noise (docs/perception.md).
  static DetectionNoiseConfig robust_training();
  bool any() const;
  // Throws ConfigError naming the field ("DetectionNoiseConfig.dropout_rate = 2: expected ...").
  void validate() const;
};

// The fields as (name, value) pairs in declaration order, names as in the struct (for JSON
// reports and dataset attributes; integers and probabilities as doubles).
std::vector<std::pair<std::string, double>> noise_fields(const DetectionNoiseConfig& config);

// `config` with its errors `scale` times as large (>= 0): the jitter, size bias and box-edge
// lengths and the occlusion, dropout and false-detection rates (rates capped at 1); the
// probabilities of jitter and box, the sizes of occlusion and false detections and the latency
// unchanged. For sweeps over a noise level.
DetectionNoiseConfig scaled(const DetectionNoiseConfig& config, double scale);

// A configuration from text: comma-separated items, each a base ("none", the default,
// "training", DetectionNoiseConfig::training_default(), or "robust", robust_training()) or NAME=VALUE with NAME a field above,
// applied left to right: "centre_jitter_px=2,size_jitter=0.05,dropout_rate=0.1",
// "training,latency_frames=2". Throws ConfigError naming `where` (e.g. "--detection-noise"), the
// item and the known names; the result is validated.
DetectionNoiseConfig parse_detection_noise(std::string_view text, std::string_view where);

// What was applied to one frame.
struct AppliedNoise {
  bool jitter = false;
  bool occlusion = false;
  bool box = false;
  bool dropout = false;
  bool false_detection = false;
  bool delayed = false;  // the output is an earlier frame's (latency_frames > 0)
};

// The occluded disc: `circle` with a band of `fraction` of its diameter (in [0, 1]) cut off its
// top (smaller y) or bottom. Returns the equal-area circle at the visible part's centroid, and
// the visible part's bounding box in `visible_box` if given; std::nullopt when nothing is left.
std::optional<Circle> occlude_circle(const Circle& circle, double fraction, bool top,
                                     cv::Rect2d* visible_box = nullptr);

class DetectionNoise {
 public:
  // Throws ConfigError if `config` does not validate.
  explicit DetectionNoise(const DetectionNoiseConfig& config = {});

  // The noisy detection of one frame: `detection` is the detector's (or the exact) circle in an
  // image of size `image` (px), std::nullopt if it found nothing. Frames must come in order;
  // call reset() between streams (episodes). Never throws; allocates nothing.
  std::optional<Circle> apply(const std::optional<Circle>& detection, cv::Size image, Rng& rng,
                              AppliedNoise* applied = nullptr);

  // Empties the latency line (a new episode).
  void reset();
  const DetectionNoiseConfig& config() const { return config_; }

 private:
  DetectionNoiseConfig config_;
  // The frames still on their way: a ring of latency_frames slots, `filled` of them used.
  std::vector<std::optional<Circle>> line_;
  std::size_t head_ = 0, filled_ = 0;
};

}  // namespace seegrasp::vision
