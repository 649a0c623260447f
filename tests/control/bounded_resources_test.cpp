// Bounded resources on the controller's observation path: cv::Mat headers of 50 000 x
// 50 000 pixels (backed by untouched virtual memory, so the test itself costs nothing) are refused
// without being scanned or copied, and detections in huge source images give finite, limited
// commands.
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <climits>
#include <cmath>
#include <memory>

#include "allocation_tracker.hpp"
#include "fake_policy.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::control {
namespace {

using testing::FakePolicy;

// Read-only anonymous memory: every page is the shared zero page until written, so a 7.5 GB
// "image" occupies nothing.
class ZeroPages {
 public:
  explicit ZeroPages(std::size_t bytes) : bytes_(bytes) {
    void* p = mmap(nullptr, bytes, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    data_ = p == MAP_FAILED ? nullptr : p;
  }
  ~ZeroPages() {
    if (data_ != nullptr) munmap(data_, bytes_);
  }
  void* data() const { return data_; }

 private:
  std::size_t bytes_;
  void* data_ = nullptr;
};

constexpr int kHuge = 50000;

Controller make_controller() {
  return Controller(std::make_unique<FakePolicy>(
      32, 1, [](const cv::Mat&) { return testing::raw_for(0.1, 0.0, 0.05, 1.0); }));
}

TEST(ObservationBounds, AHugeIconicImageIsRefusedWithoutBeingCopied) {
  const ZeroPages pages(std::size_t{kHuge} * kHuge * 3);
  ASSERT_NE(pages.data(), nullptr);
  const cv::Mat image(kHuge, kHuge, CV_8UC3, pages.data());
  const test::HeapPeak peak;
  const Observation o = Observation::from_iconic(image);
  EXPECT_LT(peak.growth(), 4096u);  // the copy would have been 7.5 GB
  EXPECT_EQ(o.kind(), Observation::Kind::Invalid);
  EXPECT_STREQ(o.reason(), "invalid iconic image: larger than 4096 px, the largest iconic size");
  Controller controller = make_controller();
  const Command c = controller.tick(o, 0.04);
  EXPECT_EQ(c.status, Status::Fault);
  EXPECT_STREQ(c.reason, o.reason());
  EXPECT_THROW(controller.set_target(o), ConfigError);
}

TEST(ObservationBounds, AHugeMaskIsRefusedWithoutBeingScanned) {
  const ZeroPages pages(std::size_t{kHuge} * kHuge);
  ASSERT_NE(pages.data(), nullptr);
  const cv::Mat mask(kHuge, kHuge, CV_8UC1, pages.data());
  const test::HeapPeak peak;
  const Observation o = Observation::from_mask(mask);
  EXPECT_LT(peak.growth(), 4096u);
  EXPECT_EQ(o.kind(), Observation::Kind::Invalid);
  EXPECT_STREQ(o.reason(), "invalid mask: larger than 16384 px on a side");
  Controller controller = make_controller();
  EXPECT_EQ(controller.tick(o, 0.04).status, Status::Fault);
}

TEST(ObservationBounds, TheMaskLimitIsWhereTheHeaderSays) {
  cv::Mat strip = cv::Mat::zeros(2, Observation::kMaxMaskSide, CV_8UC1);
  strip(cv::Rect(100, 0, 10, 2)).setTo(255);
  const Observation inside = Observation::from_mask(strip);
  ASSERT_EQ(inside.kind(), Observation::Kind::Circle);
  EXPECT_NEAR(inside.circle().centre.x, 104.5, 1e-12);
  const Observation over =
      Observation::from_mask(cv::Mat::zeros(Observation::kMaxMaskSide + 1, 1, CV_8UC1));
  EXPECT_EQ(over.kind(), Observation::Kind::Invalid);
  const Observation iconic =
      Observation::from_iconic(cv::Mat::zeros(1, Observation::kMaxIconicSide, CV_8UC1));
  EXPECT_EQ(iconic.kind(), Observation::Kind::Iconic);  // not the model's size: tick's Fault
}

TEST(ObservationBounds, DetectionsInHugeSourceImagesGiveFiniteLimitedCommands) {
  Controller controller = make_controller();
  const ControllerConfig& config = controller.config();
  const cv::Size sizes[] = {{kHuge, kHuge}, {INT_MAX, INT_MAX}, {INT_MAX, 1}, {1, INT_MAX}};
  for (const cv::Size size : sizes) {
    const Observation circle =
        Observation::from_circle({size.width / 2.0, size.height / 2.0}, size.width / 8.0, size);
    const Observation box = Observation::from_box(
        {0.0, 0.0, static_cast<double>(size.width), static_cast<double>(size.height)}, size);
    for (const Observation& o : {circle, box}) {
      for (int k = 0; k < 5; ++k) {
        const Command c = controller.tick(o, config.period_s);
        ASSERT_TRUE(c.camera_linear_velocity.allFinite());
        EXPECT_LE(c.camera_linear_velocity.norm(), config.max_speed * (1 + 1e-12));
        EXPECT_TRUE(std::isfinite(c.gripper_width));
        EXPECT_NE(c.status, Status::Fault) << c.reason << " for " << size;
      }
    }
  }
}

}  // namespace
}  // namespace seegrasp::control
