#pragma once
// Text that came from a file (a dataset's attributes, a model's metadata, a config file) on its
// way into a parser or an error message. Two hazards, one place:
//   - nesting: nlohmann's parser is iterative, but copying, printing and walking a value recurse
//     once per level, so a value nested 10^5 deep overflows the stack there. Every JSON text we
//     did not write ourselves is scanned first (check_json_nesting) and refused beyond
//     kMaxJsonDepth levels, which no file of ours comes near (theirs nest 3 deep).
//   - size and control characters in messages: a value quoted in an exception's message is cut
//     to kMaxQuotedChars characters and its control characters escaped (quoted_for_message), so a
//     hostile file cannot write megabytes or terminal escape codes to the user's screen.
#include <cstddef>
#include <string>
#include <string_view>

namespace seegrasp {

inline constexpr int kMaxJsonDepth = 64;
inline constexpr std::size_t kMaxQuotedChars = 200;

// The deepest nesting of arrays and objects in `text` (0 for a scalar), counted outside strings;
// stops counting at `limit` + 1. Does not check that `text` is valid JSON.
int json_nesting_depth(std::string_view text, int limit = kMaxJsonDepth);

// Throws FormatError "<where>: JSON nested more than 64 levels deep (at byte N): refused" when
// `text` nests deeper than `max_depth`.
void check_json_nesting(std::string_view text, std::string_view where,
                        int max_depth = kMaxJsonDepth);

// `text` in double quotes for a message: control characters and DEL as \n, \t, \xNN (valid UTF-8
// passes, invalid bytes as \xNN too), cut at a character boundary after max_chars characters with
// "... (N bytes in all)" after the closing quote.
std::string quoted_for_message(std::string_view text, std::size_t max_chars = kMaxQuotedChars);

// For listings (`seegrasp inspect`): `text` as it is when it is short printable text (no control
// characters, no quotes, at most max_chars characters), else quoted_for_message(text, max_chars).
std::string shown_in_listing(std::string_view text, std::size_t max_chars = kMaxQuotedChars);

}  // namespace seegrasp
