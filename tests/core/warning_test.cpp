#include "seegrasp/core/warning.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace seegrasp {
namespace {

TEST(Warning, GoesToTheInstalledHandlerAndBackToStderrWhenCleared) {
  std::vector<std::string> seen;
  const WarningHandler before = set_warning_handler([&](const std::string& m) { seen.push_back(m); });
  warn("first");
  warn("second");
  EXPECT_EQ(seen, (std::vector<std::string>{"first", "second"}));

  const WarningHandler mine = set_warning_handler(before);
  EXPECT_TRUE(static_cast<bool>(mine));
  ::testing::internal::CaptureStderr();
  set_warning_handler(nullptr);
  warn("to stderr");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "seegrasp: warning: to stderr\n");
  EXPECT_EQ(seen.size(), 2u);
}

TEST(Warning, AHandlerThatThrowsDoesNotEscape) {
  set_warning_handler([](const std::string&) { throw std::runtime_error("handler failed"); });
  EXPECT_NO_THROW(warn("ignored"));
  set_warning_handler(nullptr);
}

TEST(Warning, HandsOneMessageAtATimeFromManyThreads) {
  int inside = 0, most = 0, count = 0;
  set_warning_handler([&](const std::string&) {
    most = std::max(most, ++inside);  // unsynchronised on purpose: the lock is what protects it
    ++count;
    --inside;
  });
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([] {
      for (int i = 0; i < 500; ++i) warn("x");
    });
  }
  for (auto& t : threads) t.join();
  set_warning_handler(nullptr);
  EXPECT_EQ(count, 2000);
  EXPECT_EQ(most, 1);
}

}  // namespace
}  // namespace seegrasp
