#pragma once
// The eye-in-hand camera as a colour camera: an RGB image of the scene, for detectors that work
// on pixels (vision/detector.hpp). A small ray caster of our own, one primary ray per sample:
//
//   per ray (pixel-centre convention of vision/circle.hpp)
//     from the camera centre -> nearest hit among the bodies (sphere, ellipsoid, cylinder, box:
//     exact ray intersections) and the table plane; a ray that hits nothing sees the room
//     (background colour)
//     shading in linear light: albedo (with the table's texture or the body's mottling)
//       x (ambient + direct x max(0, n.l) x unshadowed) + specular x direct x s(n.h) for a
//       directional light l, s(x) = x / (k - k x + x) (Schlick's stand-in for x^k, k the
//       shininess); a shadow ray toward the light tests every body
//   per pixel: one ray through its centre; a pixel on an edge (a 4-neighbour saw another surface,
//     or shadow where it saw light) is redone as the mean of supersampling^2 rays
//   per image (SensorConfig)
//     mean of the samples -> defocus (Gaussian) and linear motion blur -> exposure 2^EV ->
//     sensor noise (signal-dependent shot noise + read noise, variance shot y + read^2, from the
//     caller's Rng; each draw a sum of four uniforms, a normal to within its +-3.5 sigma tails) ->
//     clipped to [0, 1] -> sRGB-encoded 8-bit BGR
//
// The exact silhouette masks stay with sphere_renderer.hpp: this image is for detectors, the
// masks for labels and comparisons. The fingers are bodies like any other when the caller adds
// them (hand_view.hpp). Not drawn: the rest of the robot, inter-reflections, soft shadows, lens
// distortion.
//
// Frames: bodies and the table in the base frame, the camera's pose base_T_camera (camera frame
// of camera.hpp: x right, y down, z along the optical axis). Units: m; colours linear RGB in
// [0, 1]. Determinism: the same scene, pose and Rng state give the same bytes.
// Threading: a ColorRenderer holds scratch buffers and a texture cache: one per thread.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/scene.hpp"

namespace seegrasp::sim {

// How a surface reflects light: Lambertian albedo plus a white Blinn-Phong highlight, with an
// optional mottling of the albedo (value noise over `mottle_scale`-sized cells).
struct Material {
  cv::Vec3d albedo{0.5, 0.5, 0.5};  // linear RGB reflectance, each in [0, 1]
  double specular = 0.0;            // highlight weight, in [0, 1]
  double shininess = 32.0;          // Blinn-Phong exponent, in [1, 10000]
  double mottle = 0.0;              // relative albedo variation, in [0, 1)
  double mottle_scale = 0.01;       // m, > 0
  // Throws ConfigError naming `where`.field.
  void validate(const char* where) const;
};

// What a body looks like to the camera.
struct VisibleBody {
  enum class Shape {
    Sphere,     // half_extents (R, R, R)
    Ellipsoid,  // semi-axes along the body's x, y, z
    Cylinder,   // radius half_extents.x along the body's z axis, height 2 half_extents.z
    Box,        // half sides
  };
  Shape shape = Shape::Sphere;
  Eigen::Vector3d half_extents{0.03, 0.03, 0.03};                 // m, each > 0
  Eigen::Isometry3d base_T_body = Eigen::Isometry3d::Identity();  // m, base frame
  Material material;
  // Throws ConfigError naming `where`.field.
  void validate(const char* where) const;
  double bounding_radius() const;  // m
};

// The table's surface: a base colour and a procedural pattern over it.
struct TableLook {
  enum class Pattern {
    Plain,
    Grain,    // stripes bent by noise: wood
    Noise,    // blotches: stone, fabric
    Checker,  // tiles
  };
  Material material{.albedo = {0.45, 0.42, 0.38}};
  Pattern pattern = Pattern::Grain;
  double pattern_scale = 0.03;     // m: a stripe, blotch or tile, > 0
  double pattern_contrast = 0.25;  // relative albedo variation, in [0, 1)
  // Throws ConfigError naming the field.
  void validate() const;
};

// A directional light (a window, a lamp far away) and ambient light.
struct Lighting {
  Eigen::Vector3d base_to_light{0.3, -0.2, 1.0};  // base frame, toward the light (any length > 0)
  double intensity = 0.9;                         // direct irradiance, >= 0
  double ambient = 0.3;                           // >= 0
  bool shadows = true;
  // Throws ConfigError naming the field.
  void validate() const;
};

struct SensorConfig {
  int supersampling = 2;               // rays per pixel side on edges (anti-aliasing), in [1, 4]
  double exposure_ev = 0.0;            // stops: linear light x 2^EV, in [-6, 6]
  double shot_noise = 0.0;             // variance per unit of linear signal, in [0, 0.1]
  double read_noise = 0.0;             // standard deviation (linear units), in [0, 0.2]
  double blur_px = 0.0;                // defocus: Gaussian sigma (px), in [0, 10]
  double motion_blur_px = 0.0;         // length of a linear motion blur (px), in [0, 30]
  double motion_blur_angle_deg = 0.0;  // its direction in the image, from +x toward +y
  // Throws ConfigError naming the field.
  void validate() const;
};

struct ColorScene {
  TableConfig table;  // the plane (base frame)
  bool has_table = true;
  TableLook table_look;
  cv::Vec3d background{0.55, 0.57, 0.6};  // linear RGB of the room beyond the table
  std::vector<VisibleBody> bodies;
  Lighting light;
  SensorConfig sensor;
  std::uint64_t texture_seed = 0;  // the table's pattern and the bodies' mottling
  // Throws ConfigError naming the field ("ColorScene.bodies[2].half_extents ...").
  void validate() const;
};

class ColorRenderer {
 public:
  ColorRenderer();
  ~ColorRenderer();
  ColorRenderer(ColorRenderer&&) noexcept;
  ColorRenderer& operator=(ColorRenderer&&) noexcept;

  // Renders `scene` as seen from base_T_camera into `bgr` (created as resolution^2 CV_8UC3 if it
  // is not already that), drawing the sensor noise from `rng` (nothing is drawn without noise).
  // Throws ConfigError for an invalid scene or a non-finite pose.
  void render(const PinholeCamera& camera, const Eigen::Isometry3d& base_T_camera,
              const ColorScene& scene, Rng& rng, cv::Mat& bgr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// sRGB encoding of a linear value (clipped to [0, 1]): 12.92 L below 0.0031308, else
// 1.055 L^(1/2.4) - 0.055.
double srgb_encode(double linear);
double srgb_decode(double encoded);

}  // namespace seegrasp::sim
