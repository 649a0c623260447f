#include "seegrasp/control/width_streamer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "seegrasp/core/error.hpp"

namespace seegrasp::control {
namespace {

TEST(WidthStreamer, RejectsAnInvalidConfigNamingTheField) {
  try {
    WidthStreamer(WidthStreamerConfig{.min_change = std::nan("")});
    FAIL() << "accepted a NaN min_change";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("WidthStreamerConfig.min_change"), std::string::npos);
  }
  EXPECT_THROW(WidthStreamer(WidthStreamerConfig{.min_interval_s = -1}), ConfigError);
  EXPECT_THROW(WidthStreamer(WidthStreamerConfig{.min_change = 0.001, .settle_tolerance = 0.002}),
               ConfigError);
}

TEST(WidthStreamer, SendsTheFirstWidthThenOnlyChangesBeyondTheHysteresis) {
  WidthStreamer s;
  EXPECT_EQ(s.update(0.08, 0.0), 0.08);
  EXPECT_FALSE(s.update(0.079, 0.1));
  EXPECT_FALSE(s.update(0.0801, 0.2));
  EXPECT_EQ(s.update(0.074, 0.3), 0.074);
  EXPECT_FALSE(s.update(std::nan(""), 0.4));
  EXPECT_EQ(s.sends(), 2u);
}

TEST(WidthStreamer, BoundsTheSendRate) {
  WidthStreamer s(WidthStreamerConfig{.min_change = 0.001, .min_interval_s = 0.05});
  std::vector<double> times;
  // A fast close (1 m/s) sampled at 1 kHz would want a send every millisecond.
  for (int i = 0; i <= 60; ++i) {
    if (s.update(0.08 - 1e-3 * i, 1e-3 * i)) times.push_back(1e-3 * i);
  }
  ASSERT_GE(times.size(), 2u);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GE(times[i] - times[i - 1], 0.05 - 1e-12);
}

TEST(WidthStreamer, FollowsARampAndEndsExactlyOnTheFinalWidth) {
  WidthStreamer s;
  std::vector<double> sent;
  // The controller closes from 0.08 to 0.0523 at 0.1 m/s, then holds; sampled at 25 Hz.
  double width = 0.08;
  for (int k = 0; k < 50; ++k) {
    const double t = 0.04 * k;
    width = std::max(0.0523, 0.08 - 0.1 * t);
    if (auto w = s.update(width, t)) sent.push_back(*w);
  }
  ASSERT_FALSE(sent.empty());
  EXPECT_EQ(sent.back(), 0.0523);
  // Each move is worth its blocking time: at least min_change, except the final correction.
  for (std::size_t i = 1; i + 1 < sent.size(); ++i) {
    EXPECT_GE(std::abs(sent[i] - sent[i - 1]), 0.005 - 1e-12);
  }
  EXPECT_LE(sent.size(), 7u);  // 27.7 mm in 5 mm steps, plus the first and the last
}

TEST(WidthStreamer, ResetSendsAgain) {
  WidthStreamer s;
  EXPECT_TRUE(s.update(0.05, 0.0));
  EXPECT_FALSE(s.update(0.05, 1.0));
  s.reset();
  EXPECT_EQ(s.update(0.05, 1.1), 0.05);
}

}  // namespace
}  // namespace seegrasp::control
