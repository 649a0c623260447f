// libFuzzer target for the controller's observation -> command path. Build with clang
// and -DSEEGRASP_FUZZ=ON (tests/control/CMakeLists.txt); run it with tools/fuzz.sh controller N.
//
// The bytes choose a configuration (valid or not), a policy (input size and channels, label
// ranges, and every raw output it returns, NaN, infinity and exceptions included), and then a
// sequence of operations: observations made from masks, boxes, circles and iconic images of
// random sizes, types and contents (views into larger images too), with awkward time steps;
// set_target, reset and moves of the Controller; and 1 kHz CommandFilter steps with awkward
// rotations and time steps after each tick.
//
// What must hold on every tick (controller.hpp, command_filter.hpp, motion_limiter.hpp): nothing
// throws out of tick() or update(); the velocity is finite, |v| <= max_speed, and the measured
// acceleration and jerk stay within max_accel and max_jerk; the width is finite, in
// [0, max_width], and moves at most max_width_speed * dt; the reason is a non-empty text and
// sequence numbers count ticks. A violation traps (a crash for libFuzzer).
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"

namespace {

using namespace seegrasp::control;

#define FUZZ_CHECK(condition)           \
  do {                                  \
    if (!(condition)) __builtin_trap(); \
  } while (0)

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The fuzzer's bytes as decisions; past the end it reads zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  unsigned below(unsigned n) { return byte() % n; }
  bool chance(unsigned in_256) { return byte() < in_256; }
  double unit() { return byte() / 255.0; }  // [0, 1]
  template <typename T>
  T raw() {
    T value{};
    unsigned char bytes[sizeof(T)] = {};
    for (auto& c : bytes) c = byte();
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  }
  bool done() const { return pos_ >= size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// Between lo and hi on a log scale.
double log_between(Bytes& b, double lo, double hi) {
  return std::exp(std::log(lo) + b.unit() * (std::log(hi) - std::log(lo)));
}

// Doubles that break naive code, or an ordinary value in [lo, hi].
double awkward(Bytes& b, double lo, double hi) {
  static constexpr double kSpecial[] = {kNan, kInf, -kInf, 0.0, -0.0, 1e300, -1e300, 1e-300,
                                        5e-324, 2147483647.0, -2147483648.0, 1e18};
  if (b.chance(40)) return kSpecial[b.below(std::size(kSpecial))];
  if (b.chance(8)) return b.raw<double>();
  return lo + b.unit() * (hi - lo);
}

// Image sides: mostly small, sometimes zero, one, or wide (the mask scan's 64-bit path).
int side(Bytes& b) {
  static constexpr int kSides[] = {0, 1, 2, 7, 8, 31, 32, 33, 64, 4097, 5000};
  return b.chance(200) ? static_cast<int>(b.below(65)) : kSides[b.below(std::size(kSides))];
}

// An image of the given type: black, a filled block, or bytes from the input; sometimes a view
// into a larger image (not continuous, offset data pointer).
cv::Mat image(Bytes& b, int type, int rows, int cols) {
  if (rows <= 0 || cols <= 0) return cv::Mat();
  if (static_cast<long long>(rows) * cols > 40000) {  // wide strips only: keep runs fast
    rows = std::min(rows, 2);
  }
  const bool view = b.chance(48);
  cv::Mat full(rows + (view ? 3 : 0), cols + (view ? 5 : 0), type, cv::Scalar::all(0));
  switch (b.below(3)) {
    case 0:
      break;
    case 1: {
      const int r0 = static_cast<int>(b.below(static_cast<unsigned>(full.rows)));
      const int c0 = static_cast<int>(b.below(static_cast<unsigned>(full.cols)));
      const int h = 1 + static_cast<int>(b.below(static_cast<unsigned>(full.rows - r0)));
      const int w = 1 + static_cast<int>(b.below(static_cast<unsigned>(full.cols - c0)));
      full(cv::Rect(c0, r0, w, h)).setTo(cv::Scalar::all(b.chance(128) ? 255 : b.byte()));
      break;
    }
    default:
      for (int r = 0; r < full.rows && r < 64; ++r) {
        std::uint8_t* p = full.ptr<std::uint8_t>(r);
        for (std::size_t k = 0; k < full.cols * full.elemSize() && k < 256; ++k) p[k] = b.byte();
      }
  }
  if (!view) return full;
  return full(cv::Rect(1 + static_cast<int>(b.below(5)), 1 + static_cast<int>(b.below(3)), cols,
                       rows));
}

int mat_type(Bytes& b) {
  static constexpr int kTypes[] = {CV_8UC1, CV_8UC1, CV_8UC1, CV_8UC3, CV_8UC4,
                                   CV_8SC1, CV_16UC1, CV_32FC1, CV_64FC3, CV_8UC2};
  return kTypes[b.below(std::size(kTypes))];
}

cv::Size source_size(Bytes& b) {
  static constexpr int kSides[] = {640, 480, 224, 1, 0, -1, 2147483647, 50000, 3};
  return {kSides[b.below(std::size(kSides))], kSides[b.below(std::size(kSides))]};
}

Observation observation(Bytes& b, int iconic_size, int iconic_channels) {
  switch (b.below(6)) {
    case 0: {
      const cv::Mat mask = image(b, mat_type(b), side(b), side(b));
      return Observation::from_mask(mask, b.chance(128) ? seegrasp::vision::MaskEncoding::Binary
                                                        : seegrasp::vision::MaskEncoding::Coverage);
    }
    case 1:
      return Observation::from_box(
          {awkward(b, -100, 700), awkward(b, -100, 500), awkward(b, 0, 400), awkward(b, 0, 400)},
          source_size(b));
    case 2:
      return Observation::from_circle({awkward(b, -100, 700), awkward(b, -100, 500)},
                                      awkward(b, 0, 300), source_size(b));
    case 3: {
      // Mostly the model's own size and type, so the policy runs.
      const bool exact = b.chance(192);
      const int type = exact ? CV_MAKETYPE(CV_8U, b.chance(128) ? iconic_channels
                                                                : 4 - iconic_channels)
                             : mat_type(b);
      const int rows = exact ? iconic_size : side(b);
      const int cols = exact ? iconic_size : side(b);
      return Observation::from_iconic(image(b, type, rows, cols));
    }
    case 4:
      return Observation::none();
    default:
      return Observation::from_circle({320, 240}, 5 + 100 * b.unit(), {640, 480});
  }
}

// A policy whose outputs and failures come from the bytes. It checks the image it is given.
class FuzzPolicy : public Policy {
 public:
  FuzzPolicy(Bytes& bytes, seegrasp::vision::IconicConfig input,
             seegrasp::nn::LabelNormalization normalization)
      : bytes_(bytes), input_(input), normalization_(normalization) {}

  seegrasp::vision::IconicConfig input() const override { return input_; }
  seegrasp::nn::LabelNormalization label_normalization() const override { return normalization_; }
  void set_target(const cv::Mat& target) override {
    check_image(target);
    if (bytes_.chance(8)) throw seegrasp::ConfigError("fuzz policy refuses this target");
  }
  std::array<float, 4> predict(const cv::Mat& current) override {
    check_image(current);
    const unsigned what = bytes_.below(64);
    if (what == 0) throw std::runtime_error("fuzz policy failure");
    if (what == 1) throw 42;  // not even a std::exception
    std::array<float, 4> out{};
    for (float& x : out) {
      static constexpr float kSpecial[] = {std::numeric_limits<float>::quiet_NaN(),
                                           std::numeric_limits<float>::infinity(),
                                           -std::numeric_limits<float>::infinity(),
                                           std::numeric_limits<float>::max(),
                                           -std::numeric_limits<float>::max(),
                                           1e30f,
                                           -1e30f,
                                           std::numeric_limits<float>::denorm_min(),
                                           0.5f,
                                           0.0f,
                                           1.0f};
      if (bytes_.chance(24))
        x = kSpecial[bytes_.below(std::size(kSpecial))];
      else if (bytes_.chance(8))
        x = bytes_.raw<float>();
      else
        x = static_cast<float>(-0.3 + 1.6 * bytes_.unit());
    }
    return out;
  }
  std::string describe() const override { return "fuzz policy"; }

 private:
  // The Controller promises an image of the policy's size and type; every pixel is read, so a
  // bad buffer shows under ASan.
  void check_image(const cv::Mat& m) const {
    FUZZ_CHECK(m.rows == input_.size && m.cols == input_.size);
    FUZZ_CHECK(m.type() == CV_MAKETYPE(CV_8U, input_.channels));
    unsigned sum = 0;
    for (int r = 0; r < m.rows; ++r) {
      const std::uint8_t* p = m.ptr<std::uint8_t>(r);
      for (int c = 0; c < m.cols * m.channels(); ++c) sum += p[c];
    }
    sink_ += sum;
  }

  Bytes& bytes_;
  seegrasp::vision::IconicConfig input_;
  seegrasp::nn::LabelNormalization normalization_;
  mutable unsigned sink_ = 0;
};

// Speed, acceleration and jerk of a velocity sequence, measured as motion_limiter.hpp defines
// them, with the floating-point allowance of tests/control/limit_checker.hpp. Steps shorter than
// 0.1 ms are checked for speed only: rounding of v divided by a tiny dt says nothing about the
// limiter, and the next step's jerk is skipped for the same reason.
class Limits {
 public:
  Limits(double speed, double accel, double jerk) : speed_(speed), accel_(accel), jerk_(jerk) {}

  void add(const Eigen::Vector3d& v, double dt) {
    FUZZ_CHECK(v.allFinite());
    FUZZ_CHECK(v.norm() <= speed_ * (1 + 1e-9) + 1e-12);
    if (dt < 1e-4) {
      v_ = v;
      known_ = false;
      return;
    }
    const Eigen::Vector3d a = (v - v_) / dt;
    FUZZ_CHECK(a.norm() <= accel_ * (1 + 1e-9) + 1e-9);
    if (known_) FUZZ_CHECK((a - a_).norm() <= jerk_ * dt * (1 + 1e-9) + 1e-9);
    v_ = v;
    a_ = a;
    known_ = true;
  }
  void restart() {
    v_.setZero();
    a_.setZero();
    known_ = true;
  }

 private:
  double speed_, accel_, jerk_;
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero(), a_ = Eigen::Vector3d::Zero();
  bool known_ = true;
};

// Time steps around a nominal period, and the ones the contract says are refused.
double time_step(Bytes& b, double period) {
  static constexpr double kOdd[] = {0.0, -0.0, -0.04, kNan, kInf, -kInf, 1e-300, 5e-324,
                                    1e-9,  1e-4, 0.2,   3.0,  1e3,  1e300};
  if (b.chance(40)) return kOdd[b.below(std::size(kOdd))];
  return period * (0.5 + b.unit());
}

Eigen::Matrix3d rotation(Bytes& b) {
  switch (b.below(8)) {
    case 0:
      return Eigen::Matrix3d::Constant(kNan);
    case 1:
      return 2.0 * Eigen::Matrix3d::Identity();  // not orthonormal
    case 2:
    case 3: {
      Eigen::Quaterniond q(b.unit() - 0.5, b.unit() - 0.5, b.unit() - 0.5, b.unit() - 0.5);
      if (q.norm() < 1e-3) return Eigen::Matrix3d::Identity();
      return q.normalized().toRotationMatrix();
    }
    default:
      return Eigen::Matrix3d::Identity();
  }
}

ControllerConfig config_from(Bytes& b) {
  ControllerConfig c;
  if (b.chance(64)) {  // the defaults, with the opening a policy without a setup needs
    c.max_width = 0.08;
    return c;
  }
  c.max_speed = log_between(b, 1e-3, 10.0);
  c.max_accel = log_between(b, 1e-2, 1e3);
  c.max_jerk = log_between(b, 1e-1, 1e5);
  c.stop_speed = b.chance(48) ? 0.0 : b.unit() * c.max_speed;
  const double max_width = log_between(b, 1e-3, 1.0);
  c.max_width = max_width;
  c.object_width = b.unit() * max_width;
  c.max_width_speed = log_between(b, 1e-3, 10.0);
  c.period_s = log_between(b, 1e-3, 0.5);
  c.stale_after_s = b.chance(64) ? 0.0 : c.period_s * (1.0 + 10 * b.unit());
  if (b.chance(8)) {  // an invalid field: the constructor must refuse it with ConfigError
    double* fields[] = {&c.max_speed, &c.max_accel, &c.max_jerk, &c.stop_speed, &c.period_s,
                        &c.object_width};
    *fields[b.below(std::size(fields))] = awkward(b, -1, 1);
  }
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b(data, size);
  const ControllerConfig config = config_from(b);
  seegrasp::vision::IconicConfig input;
  input.size = b.chance(16) ? static_cast<int>(b.below(10)) : 8 + static_cast<int>(b.below(57));
  input.channels = b.chance(128) ? 1 : 3;
  input.min_radius_px = b.chance(224) ? 1.0 : awkward(b, 0, 20);
  seegrasp::nn::LabelNormalization normalization;
  for (int i = 0; i < 4; ++i) {
    normalization.action_min[i] = b.chance(224) ? (i < 3 ? -0.5 : 0.0) : awkward(b, -2, 2);
    normalization.action_max[i] = b.chance(224) ? (i < 3 ? 0.5 : 1.0) : awkward(b, -2, 2);
  }

  std::optional<Controller> controller;
  std::optional<CommandFilter> filter;
  try {
    controller.emplace(std::make_unique<FuzzPolicy>(b, input, normalization), config);
    filter.emplace(controller->config());
  } catch (const seegrasp::ConfigError&) {
    return 0;  // refused at construction, as documented
  }

  Limits tick_limits(config.max_speed, config.max_accel, config.max_jerk);
  Limits filter_limits(config.max_speed, config.max_accel, config.max_jerk);
  const double max_width = *controller->config().max_width;
  double width = max_width;
  std::uint64_t sequence = 0;
  Eigen::Vector3d filtered = Eigen::Vector3d::Zero();

  for (int step = 0; step < 200 && !b.done(); ++step) {
    const unsigned op = b.below(32);
    if (op == 0) {
      try {
        controller->set_target(observation(b, input.size, input.channels));
      } catch (const seegrasp::ConfigError&) {
      }
      continue;
    }
    if (op == 2) {
      // A moved-from Controller answers Fault; moving it back restores it.
      Controller moved = std::move(*controller);
      const Command c = controller->tick(Observation::none(), 0.04);
      FUZZ_CHECK(c.status == Status::Fault && c.reason != nullptr);
      *controller = std::move(moved);
      continue;
    }

    const Observation obs = observation(b, input.size, input.channels);
    const double dt = time_step(b, config.period_s);
    const Command c = controller->tick(obs, dt);
    const bool dt_ok = dt > 0 && std::isfinite(dt);
    const double h = dt_ok ? dt : config.period_s;
    tick_limits.add(c.camera_linear_velocity, h);
    FUZZ_CHECK(std::isfinite(c.gripper_width));
    FUZZ_CHECK(c.gripper_width >= 0 && c.gripper_width <= max_width);
    FUZZ_CHECK(std::abs(c.gripper_width - width) <=
               config.max_width_speed * h * (1 + 1e-9) + 1e-15);
    FUZZ_CHECK(c.reason != nullptr && c.reason[0] != '\0');
    FUZZ_CHECK(c.sequence == ++sequence);
    if (!dt_ok) FUZZ_CHECK(c.status == Status::Fault);
    width = c.gripper_width;
    // reset() is for an arm at rest: only then, and the measurements restart with it.
    if (op == 1 && c.camera_linear_velocity.isZero(0.0)) {
      controller->reset();
      tick_limits.restart();
      width = max_width;
    }

    // The 1 kHz stage after it.
    for (unsigned k = b.below(4); k > 0; --k) {
      const double fdt = b.chance(24) ? time_step(b, 0.001) : 0.001;
      const FilteredCommand f = filter->update(c, rotation(b), fdt);
      FUZZ_CHECK(f.reason != nullptr && f.reason[0] != '\0');
      FUZZ_CHECK(std::isfinite(f.gripper_width));
      if (fdt == 0.0) {
        FUZZ_CHECK(f.base_linear_velocity == filtered);  // dt == 0 holds the output
        continue;
      }
      filter_limits.add(f.base_linear_velocity, fdt > 0 && std::isfinite(fdt) ? fdt : 0.001);
      filtered = f.base_linear_velocity;
    }
  }
  return 0;
}
