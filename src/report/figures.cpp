#include "seegrasp/report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/report/plot.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace seegrasp::report {

namespace {

namespace fs = std::filesystem;
using eval::EpisodeResult;
using eval::EvalConfig;
using eval::Evaluation;
using eval::Scenario;
using eval::SynergySample;
using eval::TickRecord;
using vision::write_png;

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kFloor(215, 215, 215);

fs::path with_suffix(const fs::path& png, const char* extension) {
  fs::path p = png;
  p.replace_extension(extension);
  return p;
}

// <png stem>.runs.csv: the label of each run, in the order of the figure CSV's "run" column.
template <typename Labelled>
fs::path write_run_labels(const fs::path& png, const std::vector<Labelled>& runs) {
  std::string legend = "run,label\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    legend.append(std::to_string(i)).append(",").append(runs[i].first).append("\n");
  }
  const fs::path labels = with_suffix(png, ".runs.csv");
  write_file_atomically(labels, legend);
  return labels;
}

const EpisodeResult* traced(const Evaluation& e, int preferred) {
  if (preferred >= 0 && preferred < static_cast<int>(e.episodes.size()) &&
      !e.episodes[static_cast<std::size_t>(preferred)].ticks.empty()) {
    return &e.episodes[static_cast<std::size_t>(preferred)];
  }
  for (const EpisodeResult& r : e.episodes) {
    if (!r.ticks.empty()) return &r;
  }
  return nullptr;
}

std::string describe(const EvalConfig& c) {
  std::string s =
      std::string(controller_name(c.controller)) + ", " + std::string(scenario_name(c.scenario));
  if (c.scenario == Scenario::Dynamic) {
    char b[48];
    std::snprintf(b, sizeof b, " %.0f mm/s", c.target_speed * 1e3);
    s += b;
  }
  if (c.tilt_deg > 0) s += ", tilt " + std::to_string(static_cast<int>(c.tilt_deg)) + " deg";
  if (c.precision) s += ", precision";
  return s;
}

// The episodes' box (whole 5 cm steps), seen from one fixed direction, fitted to the image.
struct Scene3d {
  static constexpr double kStep = 0.05;  // m, the grid
  OrthographicView view;
  Eigen::Vector3d lo, hi;
  ViewportMap map;
  cv::Point2d px(const Eigen::Vector3d& p) const { return map(view.project(p)); }
};

// The floor box: every point's x, y; z from the lowest ball bottom. Not finite if no ticks.
std::pair<Eigen::Vector3d, Eigen::Vector3d> path_box(
    const std::vector<const EpisodeResult*>& shown) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const EpisodeResult* r : shown) {
    for (const TickRecord& t : r->ticks) {
      for (const Eigen::Vector3d& p : {t.base_p_grasp, t.base_p_ball}) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      lo.z() = std::min(lo.z(), t.base_p_ball.z() - r->ball_radius);
    }
  }
  return {lo, hi};
}

Scene3d fit_scene(Eigen::Vector3d lo, Eigen::Vector3d hi, cv::Size size) {
  const double step = Scene3d::kStep;
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::floor(lo[k] / step) * step;
    hi[k] = std::ceil(hi[k] / step) * step;
    if (hi[k] - lo[k] < step) hi[k] = lo[k] + step;
  }
  const OrthographicView view(-58.0, 24.0);
  Eigen::Vector2d plo = Eigen::Vector2d::Constant(INFINITY), phi = -plo;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    const Eigen::Vector2d q = view.project(p);
    plo = plo.cwiseMin(q);
    phi = phi.cwiseMax(q);
  }
  return Scene3d{view, lo, hi, ViewportMap(plo, phi, size, 48)};
}

// Floor grid and the box's vertical edges, then the axes' ticks and names.
void draw_box(const Scene3d& s, cv::Mat& img) {
  const Eigen::Vector3d& lo = s.lo;
  const Eigen::Vector3d& hi = s.hi;
  const double step = Scene3d::kStep;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += step) {
    cv::line(img, s.px({x, lo.y(), lo.z()}), s.px({x, hi.y(), lo.z()}), kFloor, 1, cv::LINE_AA);
  }
  for (double y = lo.y(); y <= hi.y() + 1e-9; y += step) {
    cv::line(img, s.px({lo.x(), y, lo.z()}), s.px({hi.x(), y, lo.z()}), kFloor, 1, cv::LINE_AA);
  }
  for (double z = lo.z(); z <= hi.z() + 1e-9; z += step) {
    cv::line(img, s.px({lo.x(), hi.y(), z}), s.px({hi.x(), hi.y(), z}), kFloor, 1, cv::LINE_AA);
    cv::line(img, s.px({lo.x(), lo.y(), z}), s.px({lo.x(), hi.y(), z}), kFloor, 1, cv::LINE_AA);
  }
  char label[96];
  auto tick = [&](const Eigen::Vector3d& at, double value, cv::Point offset) {
    std::snprintf(label, sizeof label, "%.2f", value);
    cv::putText(img, label, cv::Point(s.px(at)) + offset, cv::FONT_HERSHEY_SIMPLEX, 0.36, kInk, 1,
                cv::LINE_AA);
  };
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += 2 * step)
    tick({x, lo.y(), lo.z()}, x, {-14, 16});
  for (double y = lo.y(); y <= hi.y() + 1e-9; y += 2 * step) tick({hi.x(), y, lo.z()}, y, {6, 12});
  for (double z = lo.z(); z <= hi.z() + 1e-9; z += 2 * step) tick({lo.x(), hi.y(), z}, z, {-40, 4});
  cv::putText(img, "x (m)",
              cv::Point(s.px({0.5 * (lo.x() + hi.x()), lo.y(), lo.z()})) + cv::Point(-30, 44),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
  cv::putText(img, "y (m)",
              cv::Point(s.px({hi.x(), 0.5 * (lo.y() + hi.y()), lo.z()})) + cv::Point(30, 24),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
  cv::putText(img, "z (m)", cv::Point(s.px({lo.x(), hi.y(), hi.z()})) + cv::Point(-48, 18),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
}

// Balls first (behind every path), as outlines over a light fill, with their paths if they
// moved.
void draw_balls(const Scene3d& s, const std::vector<const EpisodeResult*>& shown, cv::Mat& img) {
  for (const EpisodeResult* r : shown) {
    for (std::size_t k = 1; k < r->ticks.size(); ++k) {
      if ((r->ticks[k].base_p_ball - r->ticks[k - 1].base_p_ball).norm() > 1e-9) {
        cv::line(img, s.px(r->ticks[k - 1].base_p_ball), s.px(r->ticks[k].base_p_ball),
                 cv::Scalar(160, 160, 160), 1, cv::LINE_AA);
      }
    }
    const Eigen::Vector3d ball = r->ticks.back().base_p_ball;
    const int radius = std::max(2, static_cast<int>(r->ball_radius * s.map.scale));
    cv::Mat overlay = img.clone();
    cv::circle(overlay, s.px(ball), radius, cv::Scalar(200, 225, 250), cv::FILLED, cv::LINE_AA);
    cv::addWeighted(overlay, 0.5, img, 0.5, 0.0, img);
    cv::circle(img, s.px(ball), radius, cv::Scalar(110, 160, 220), 1, cv::LINE_AA);
  }
}

// The end-effector paths, then their end markers last, so that no path hides a failure.
void draw_paths(const Scene3d& s, const std::vector<const EpisodeResult*>& shown, cv::Mat& img) {
  for (std::size_t i = 0; i < shown.size(); ++i) {
    const EpisodeResult& r = *shown[i];
    const cv::Scalar c = palette(static_cast<int>(i));
    for (std::size_t k = 1; k < r.ticks.size(); ++k) {
      cv::line(img, s.px(r.ticks[k - 1].base_p_grasp), s.px(r.ticks[k].base_p_grasp), c, 2,
               cv::LINE_AA);
    }
    cv::circle(img, s.px(r.ticks.front().base_p_grasp), 4, c, cv::FILLED, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < shown.size(); ++i) {
    const EpisodeResult& r = *shown[i];
    const cv::Point end = s.px(r.ticks.back().base_p_grasp);
    if (r.success) {
      cv::drawMarker(img, end, palette(static_cast<int>(i)), cv::MARKER_TILTED_CROSS, 9, 2);
    } else {
      cv::drawMarker(img, end, cv::Scalar(255, 255, 255), cv::MARKER_TILTED_CROSS, 15, 5);
      cv::drawMarker(img, end, cv::Scalar(0, 0, 220), cv::MARKER_TILTED_CROSS, 13, 2);
    }
  }
}

void draw_3d(const Evaluation& e, int max_paths, cv::Mat& img) {
  std::vector<const EpisodeResult*> shown;
  for (const EpisodeResult& r : e.episodes) {
    if (!r.ticks.empty() && static_cast<int>(shown.size()) < max_paths) shown.push_back(&r);
  }
  const auto [lo, hi] = path_box(shown);
  if (!std::isfinite(lo.x())) return;
  const Scene3d scene = fit_scene(lo, hi, img.size());
  draw_box(scene, img);
  draw_balls(scene, shown, img);
  draw_paths(scene, shown, img);
  char label[96];
  std::snprintf(label, sizeof label, "%zu of %zu episodes", shown.size(), e.episodes.size());
  cv::putText(img, std::string(label) + ": dot = start, x = end (red x = failed)",
              {12, img.rows - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.42, kInk, 1, cv::LINE_AA);
}

}  // namespace

std::vector<fs::path> write_episode_figures(const Evaluation& e, const fs::path& dir,
                                            const std::string& prefix, int max_paths, int episode) {
  fs::create_directories(dir);
  std::vector<fs::path> written;
  const std::string what = describe(e.config);

  // ---- trajectories (Fig. 5 / 6) ----
  {
    cv::Mat img(620, 760, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::Mat below_title = img(cv::Rect(0, 36, img.cols, img.rows - 36));
    draw_3d(e, max_paths, below_title);
    const std::string title = "End-effector trajectories (" + what + ")";
    cv::putText(img, title, {12, 26}, cv::FONT_HERSHEY_SIMPLEX, 0.6, kInk, 1, cv::LINE_AA);
    const fs::path png = dir / (prefix + "trajectories_3d.png");
    write_png(png, img);
    std::vector<std::vector<double>> rows;
    for (const EpisodeResult& r : e.episodes) {
      for (const TickRecord& t : r.ticks) {
        rows.push_back({static_cast<double>(r.index), t.time, t.base_p_grasp.x(),
                        t.base_p_grasp.y(), t.base_p_grasp.z(), t.base_p_camera.x(),
                        t.base_p_camera.y(), t.base_p_camera.z(), t.base_p_ball.x(),
                        t.base_p_ball.y(), t.base_p_ball.z(), r.success ? 1.0 : 0.0});
      }
    }
    const fs::path csv = with_suffix(png, ".csv");
    write_csv(csv,
              {"episode", "t_s", "grasp_x_m", "grasp_y_m", "grasp_z_m", "camera_x_m", "camera_y_m",
               "camera_z_m", "ball_x_m", "ball_y_m", "ball_z_m", "success"},
              rows);
    written.insert(written.end(), {png, csv});
  }

  // ---- control signals (Fig. 7 / 8) ----
  if (const EpisodeResult* r = traced(e, episode)) {
    std::vector<double> t, vx, vy, vz, w, dist;
    for (const TickRecord& k : r->ticks) {
      t.push_back(k.time);
      vx.push_back(k.command.x() * 1e3);
      vy.push_back(k.command.y() * 1e3);
      vz.push_back(k.command.z() * 1e3);
      w.push_back(k.width * 1e3);
      dist.push_back(k.camera_error.norm() * 1e3);
    }
    char title[160];
    std::snprintf(title, sizeof title, "Control signals, episode %llu (%s)",
                  static_cast<unsigned long long>(r->index), what.c_str());
    Plot velocity(title, "time (s)", "velocity, tool frame (mm/s)");
    velocity.add({.label = "vx", .x = t, .y = vx, .colour = palette(0)})
        .add({.label = "vy", .x = t, .y = vy, .colour = palette(1)})
        .add({.label = "vz", .x = t, .y = vz, .colour = palette(2)})
        .h_line(0.0);
    Plot width("Gripper width command", "time (s)", "width (mm)");
    width.add({.label = "width", .x = t, .y = w, .colour = palette(3)})
        .h_line(r->object_width * 1e3, "object width w_s");
    Plot distance("Distance to the grasp pose", "time (s)", "distance (mm)");
    distance.add({.label = "|ball - grasp point|", .x = t, .y = dist, .colour = palette(4)});
    if (std::isfinite(r->time_to_converge_s)) {
      velocity.v_line(r->time_to_converge_s, "converged");
      width.v_line(r->time_to_converge_s, "converged");
      distance.v_line(r->time_to_converge_s, "converged");
    }
    const fs::path png = dir / (prefix + "control_signals.png");
    write_png(png, vstack({velocity.render({760, 330}), width.render({760, 260}),
                           distance.render({760, 260})}));
    std::vector<std::vector<double>> rows;
    for (const TickRecord& k : r->ticks) {
      rows.push_back({k.time, k.command.x(), k.command.y(), k.command.z(), k.command.norm(),
                      k.width, k.camera_error.norm(), static_cast<double>(k.status),
                      k.sent_mean.x(), k.sent_mean.y(), k.sent_mean.z()});
    }
    const fs::path csv = with_suffix(png, ".csv");
    write_csv(csv,
              {"t_s", "vx_m_s", "vy_m_s", "vz_m_s", "speed_m_s", "width_m", "distance_m",
               "status(0=approaching,1=converged,2=no_target,3=fault)", "sent_base_vx_m_s",
               "sent_base_vy_m_s", "sent_base_vz_m_s"},
              rows);
    written.insert(written.end(), {png, csv});
  }
  return written;
}

std::vector<fs::path> write_synergy_figure(
    const std::vector<std::pair<std::string, const Evaluation*>>& runs, const fs::path& png) {
  if (!png.parent_path().empty()) fs::create_directories(png.parent_path());
  Plot plot("Arm-gripper synergy s = v_g / v_a (paper Fig. 11)", "distance to the grasp pose (cm)",
            "synergy s");
  std::vector<std::vector<double>> rows;
  double top = 1.0;
  // Log-spaced bins from 2 mm to 32 cm for the mean curve.
  std::vector<double> edges;
  for (double d = 0.002; d < 0.5; d *= 1.4142) edges.push_back(d);
  std::vector<Series> means;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& [label, e] = runs[i];
    std::vector<double> x, y;
    std::vector<double> sum(edges.size(), 0.0), count(edges.size(), 0.0);
    for (const EpisodeResult& r : e->episodes) {
      for (const SynergySample& s : r.synergy) {
        x.push_back(s.distance * 100);
        y.push_back(s.synergy);
        rows.push_back({static_cast<double>(i), static_cast<double>(r.index), s.time, s.distance,
                        s.arm, s.gripper, s.synergy});
        for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
          if (s.distance >= edges[b] && s.distance < edges[b + 1]) {
            sum[b] += s.synergy;
            count[b] += 1;
          }
        }
      }
    }
    std::vector<double> mx, my;
    for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
      if (count[b] < 1) continue;
      mx.push_back(50.0 * (edges[b] + edges[b + 1]));
      my.push_back(sum[b] / count[b]);
      top = std::max(top, my.back());
    }
    const cv::Scalar c = palette(static_cast<int>(i));
    // Samples in a light tint (every run's drawn before any mean), means in full colour on top.
    const cv::Scalar light = 0.35 * c + 0.65 * cv::Scalar(255, 255, 255);
    plot.add({.label = "",
              .x = x,
              .y = y,
              .colour = light,
              .style = Series::Style::Points,
              .thickness = 2});
    // Alternate solid and dashed, thinning, so that coinciding curves (two baselines at 0)
    // stay visible.
    means.push_back({.label = label + " (binned mean)",
                     .x = mx,
                     .y = my,
                     .colour = c,
                     .style = i % 2 == 1 ? Series::Style::Dashed : Series::Style::Line,
                     .thickness = std::max(2, 4 - static_cast<int>(i))});
  }
  for (Series& m : means) plot.add(std::move(m));
  plot.x_range(0.0, 32.0).y_range(-0.5, std::ceil(std::min(top * 1.3, 30.0)));
  write_png(png, plot.render({760, 460}));
  const fs::path csv = with_suffix(png, ".csv");
  std::vector<std::string> header = {"run", "episode", "t_s", "distance_m", "v_a", "v_g", "s"};
  write_csv(csv, header, rows);
  return {png, csv, write_run_labels(png, runs)};
}

std::vector<fs::path> write_sweep_figure(
    const std::vector<std::pair<std::string, std::vector<const Evaluation*>>>& sweeps,
    const std::string& parameter, const fs::path& png) {
  if (!png.parent_path().empty()) fs::create_directories(png.parent_path());
  const bool tilt = parameter == "tilt_deg", noise = parameter == "noise_scale";
  // Speeds are drawn in mm/s, written in m/s.
  const double shown = parameter == "target_speed" ? 1e3 : 1.0;
  Plot plot(tilt    ? "Success against object-plane tilt (paper 5.6)"
            : noise ? "Success against detection noise"
                    : "Success against target speed (dynamic)",
            tilt ? "tilt (deg)" : noise ? "noise scale (x the configured noise)" : "target speed (mm/s)",
            "success rate (%)");
  std::vector<std::vector<double>> rows;
  for (std::size_t i = 0; i < sweeps.size(); ++i) {
    std::vector<double> x, y;
    for (const Evaluation* e : sweeps[i].second) {
      const double value = eval::sweep_value(e->config, parameter);
      x.push_back(value * shown);
      y.push_back(100.0 * e->aggregate.success_rate);
      rows.push_back({static_cast<double>(i), value, e->aggregate.success_rate,
                      static_cast<double>(e->aggregate.episodes)});
    }
    const cv::Scalar c = palette(static_cast<int>(i));
    plot.add({.label = sweeps[i].first, .x = x, .y = y, .colour = c, .thickness = 2});
    plot.add(
        {.label = "", .x = x, .y = y, .colour = c, .style = Series::Style::Points, .thickness = 5});
  }
  plot.y_range(0.0, 105.0);
  write_png(png, plot.render({720, 420}));
  const fs::path csv = with_suffix(png, ".csv");
  write_csv(csv,
            {"run", tilt ? "tilt_deg" : noise ? "noise_scale" : "target_speed_m_s", "success_rate",
             "episodes"},
            rows);
  return {png, csv, write_run_labels(png, sweeps)};  // the controllers' names
}

}  // namespace seegrasp::report
