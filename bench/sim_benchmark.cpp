// Cost of the simulator's pieces and of one whole control tick, on one core.
//
//   BM_ControlTick   what the expert/evaluation pays per 25 Hz tick: 10 physics substeps, each
//                    with forward kinematics + the Cartesian DLS controller, then the camera mask
//                    and the iconic image at 224 px. Target: <= 0.5 ms.
//   BM_ColorCamera   the colour camera's frame (resolution, distractors); BM_HsvDetector the
//                    HSV detector on it.
#include <benchmark/benchmark.h>

#include <cmath>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/appearance.hpp"
#include "seegrasp/sim/color_camera.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/sim/velocity_controller.hpp"
#include "seegrasp/sim/world.hpp"
#include "seegrasp/vision/hsv_detector.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "sim_workloads.hpp"

namespace {

using namespace seegrasp;
using namespace seegrasp::sim;

using bench::circling_velocity;
using bench::panda_description;

void BM_ControlTick(benchmark::State& state) {
  bench::SimTick workload(/*iconic_channels=*/1, /*ball_radius=*/0.04);
  for (auto _ : state) benchmark::DoNotOptimize(workload.tick());
  state.counters["ticks/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ControlTick)->Unit(benchmark::kMicrosecond);

void BM_PhysicsTick(benchmark::State& state) {
  World world(panda_description());
  long k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(world.step(circling_velocity(k++)));
}
BENCHMARK(BM_PhysicsTick)->Unit(benchmark::kMicrosecond);

void BM_ForwardKinematics(benchmark::State& state) {
  const Kinematics kin(panda_description(), panda::kCameraLink);
  KinematicState s = kin.make_state();
  JointVector q = panda::start_configuration();
  for (auto _ : state) {
    q[0] += 1e-9;
    kin.forward(q, s);
    benchmark::DoNotOptimize(s.base_T_link.back());
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_Jacobian(benchmark::State& state) {
  const Kinematics kin(panda_description(), panda::kCameraLink);
  KinematicState s = kin.make_state();
  kin.forward(panda::start_configuration(), s);
  Jacobian j;
  for (auto _ : state) {
    kin.jacobian(s, kin.tip_link(), Eigen::Vector3d::Zero(), j);
    benchmark::DoNotOptimize(j);
  }
}
BENCHMARK(BM_Jacobian);

void BM_CartesianController(benchmark::State& state) {
  const Kinematics kin(panda_description(), panda::kCameraLink);
  KinematicState s = kin.make_state();
  kin.forward(panda::start_configuration(), s);
  const CartesianVelocityController c(kin, kin.tip_link());
  const Eigen::Matrix3d hold = kin.base_T_link(s, kin.tip_link()).linear();
  for (auto _ : state) benchmark::DoNotOptimize(c.solve(s, {0.1, 0.05, -0.08}, &hold, 0.004));
}
BENCHMARK(BM_CartesianController);

void BM_PlacementIk(benchmark::State& state) {
  const Kinematics kin(panda_description(), panda::kCameraLink);
  KinematicState s = kin.make_state();
  const Eigen::Isometry3d target = camera_pose_looking_along(
      {0.5, 0.1, 0.4}, -Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY());
  const JointVector seed = panda::start_configuration();
  for (auto _ : state)
    benchmark::DoNotOptimize(solve_ik(kin, kin.tip_link(), target, seed, {}, &s));
}
BENCHMARK(BM_PlacementIk)->Unit(benchmark::kMicrosecond);

// Mask rendering by the silhouette's size: radius ~ 8, 25 and 53 px (the target disc) at 224.
void BM_RenderBallMask(benchmark::State& state) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 224});
  const double distance = static_cast<double>(state.range(0)) / 1000.0;
  cv::Mat mask;
  for (auto _ : state) {
    benchmark::DoNotOptimize(render_sphere_mask(cam, {0.01, -0.005, distance}, 0.04, mask));
  }
}
BENCHMARK(BM_RenderBallMask)->Arg(800)->Arg(250)->Arg(128);

void BM_IconicFromMask(benchmark::State& state) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 224});
  cv::Mat mask, iconic;
  render_sphere_mask(cam, {0.01, -0.005, 0.25}, 0.04, mask);
  const vision::IconicConfig icfg{.size = 224, .channels = static_cast<int>(state.range(0))};
  for (auto _ : state)
    benchmark::DoNotOptimize(vision::render_iconic_from_mask(mask, icfg, iconic));
}
BENCHMARK(BM_IconicFromMask)->Arg(1)->Arg(3);

// The colour camera and the HSV detector on its frame (what `eval --camera rgb --detector hsv`
// adds per tick): camera resolution, distractors; the ball ~0.2 m below the camera.
ColorScene colour_bench_scene(int distractors, const Eigen::Vector3d& ball) {
  AppearanceConfig look;
  look.distractors_min = look.distractors_max = distractors;
  Rng rng(1);
  return draw_appearance(look, TableConfig{}, ball, 0.03, rng);
}

void BM_ColorCamera(benchmark::State& state) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = static_cast<int>(state.range(0))});
  const Eigen::Vector3d ball(0.45, 0.0, 0.03);
  const ColorScene scene = colour_bench_scene(static_cast<int>(state.range(1)), ball);
  const Eigen::Isometry3d pose =
      camera_pose_looking_along(ball + Eigen::Vector3d(0.02, -0.01, 0.2), {0, 0, -1}, {0, -1, 0});
  ColorRenderer renderer;
  Rng rng(2);
  cv::Mat image;
  for (auto _ : state) {
    renderer.render(cam, pose, scene, rng, image);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_ColorCamera)
    ->Args({96, 0})
    ->Args({96, 3})
    ->Args({224, 3})
    ->Args({384, 3})
    ->Unit(benchmark::kMicrosecond);

void BM_HsvDetector(benchmark::State& state) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = static_cast<int>(state.range(0))});
  const Eigen::Vector3d ball(0.45, 0.0, 0.03);
  const ColorScene scene = colour_bench_scene(3, ball);
  ColorRenderer renderer;
  Rng rng(2);
  cv::Mat image;
  renderer.render(
      cam,
      camera_pose_looking_along(ball + Eigen::Vector3d(0.02, -0.01, 0.2), {0, 0, -1}, {0, -1, 0}),
      scene, rng, image);
  vision::HsvDetector detector(
      {.segmentation = {.range = target_hsv_range({}), .convex_hull = true}});
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect({.image = image}).circle());
}
BENCHMARK(BM_HsvDetector)->Arg(96)->Arg(224)->Arg(384)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
