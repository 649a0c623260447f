#include "seegrasp/core/untrusted_text.hpp"

#include <gtest/gtest.h>

#include <string>

#include "seegrasp/core/error.hpp"

namespace seegrasp {
namespace {

std::string nested(std::size_t depth, const std::string& open = "[", const std::string& close = "]") {
  std::string s;
  s.reserve(depth * (open.size() + close.size()) + 1);
  for (std::size_t i = 0; i < depth; ++i) s += open;
  s += "1";
  for (std::size_t i = 0; i < depth; ++i) s += close;
  return s;
}

TEST(JsonNesting, CountsArraysAndObjectsOutsideStrings) {
  EXPECT_EQ(json_nesting_depth("1"), 0);
  EXPECT_EQ(json_nesting_depth(R"({"a": [1, {"b": 2}], "c": {}})"), 3);
  EXPECT_EQ(json_nesting_depth(R"({"a": "[[[[[[", "b\"[[": 1})"), 1);
  EXPECT_EQ(json_nesting_depth(R"(["\\", [2]])"), 2);  // an escaped backslash ends nothing
  EXPECT_EQ(json_nesting_depth(nested(64)), 64);
}

TEST(JsonNesting, RefusesAMillionLevelsWithoutRecursing) {
  const std::string deep = nested(1'000'000);
  EXPECT_EQ(json_nesting_depth(deep), kMaxJsonDepth + 1);  // stops counting there
  try {
    check_json_nesting(deep, "d.h5: /data attribute env_args");
    ADD_FAILURE() << "accepted";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()),
              "d.h5: /data attribute env_args: JSON nested more than 64 levels deep: refused "
              "(the files seegrasp writes nest a few levels)");
  }
  EXPECT_THROW(check_json_nesting(nested(1'000'000, "{\"a\":", "}"), "x"), FormatError);
  EXPECT_NO_THROW(check_json_nesting(nested(64), "x"));
  EXPECT_THROW(check_json_nesting(nested(65), "x"), FormatError);
  EXPECT_THROW(check_json_nesting(nested(3), "x", 2), FormatError);
}

TEST(QuotedForMessage, EscapesControlCharactersAndKeepsText) {
  EXPECT_EQ(quoted_for_message("plain"), "\"plain\"");
  EXPECT_EQ(quoted_for_message("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(quoted_for_message("\x1b[31mred\x07"), "\"\\u001b[31mred\\u0007\"");
  EXPECT_EQ(quoted_for_message("tab\tnew\nline\x7f"), "\"tab\\u0009new\\u000aline\\u007f\"");
  EXPECT_EQ(quoted_for_message("\xc2\x9b" "1m"), "\"\\u009b1m\"");  // C1 CSI, encoded
  EXPECT_EQ(quoted_for_message("caf\xc3\xa9 \xe2\x82\xac"), "\"caf\xc3\xa9 \xe2\x82\xac\"");
  EXPECT_EQ(quoted_for_message("bad \xff\xc3"), "\"bad \\xff\\xc3\"");
}

TEST(QuotedForMessage, CutsLongTextAtACharacterBoundary) {
  const std::string fifty_mb(50u << 20, 'n');
  const std::string q = quoted_for_message(fifty_mb);
  EXPECT_EQ(q, "\"" + std::string(200, 'n') + "...(52428800 bytes)\"");
  std::string euros;
  for (int i = 0; i < 300; ++i) euros += "\xe2\x82\xac";
  const std::string e = quoted_for_message(euros, 2);
  EXPECT_EQ(e, "\"\xe2\x82\xac\xe2\x82\xac...(900 bytes)\"");
  EXPECT_EQ(quoted_for_message(std::string(200, 'x')), "\"" + std::string(200, 'x') + "\"");
}

TEST(ShownInListing, KeepsPlainTextAndQuotesTheRest) {
  EXPECT_EQ(shown_in_listing("gripper_max_width_m"), "gripper_max_width_m");
  EXPECT_EQ(shown_in_listing("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(shown_in_listing("\x1b]0;owned\x07"), "\"\\u001b]0;owned\\u0007\"");
  EXPECT_EQ(shown_in_listing("say \"hi\""), "\"say \\\"hi\\\"\"");
  EXPECT_EQ(shown_in_listing(std::string(300, 'a'), 10), "\"aaaaaaaaaa...(300 bytes)\"");
}

}  // namespace
}  // namespace seegrasp
