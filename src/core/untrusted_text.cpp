#include "seegrasp/core/untrusted_text.hpp"

#include "seegrasp/core/error.hpp"

namespace seegrasp {
namespace {

// The length of the well-formed UTF-8 sequence at text[i] (RFC 3629), or 0.
std::size_t utf8_length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  std::size_t n = 0;
  unsigned min = 0;
  unsigned code = 0;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2, min = 0x80, code = c & 0x1Fu;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3, min = 0x800, code = c & 0x0Fu;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4, min = 0x10000, code = c & 0x07u;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3Fu);
  }
  if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return 0;
  return n;
}

void append_escaped(std::string& out, unsigned code) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += "\\u00";
  out += kHex[(code >> 4) & 15];
  out += kHex[code & 15];
}

}  // namespace

int json_nesting_depth(std::string_view text, int limit) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped character, whatever it is
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) {
        deepest = depth;
        if (deepest > limit) return deepest;
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

void check_json_nesting(std::string_view text, std::string_view where, int max_depth) {
  if (json_nesting_depth(text, max_depth) > max_depth) {
    throw FormatError(std::string(where) + ": JSON nested more than " +
                      std::to_string(max_depth) +
                      " levels deep: refused (the files seegrasp writes nest a few levels)");
  }
}

std::string quoted_for_message(std::string_view text, std::size_t max_chars) {
  std::string out = "\"";
  std::size_t chars = 0;
  for (std::size_t i = 0; i < text.size();) {
    if (chars >= max_chars) {
      out += "...(" + std::to_string(text.size()) + " bytes)";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    const std::size_t n = utf8_length(text, i);
    if (n == 0) {
      out += "\\x";
      out += "0123456789abcdef"[c >> 4];
      out += "0123456789abcdef"[c & 15];
      i += 1;
    } else if (n == 1 && (c == '"' || c == '\\')) {
      out += '\\';
      out += static_cast<char>(c);
      i += 1;
    } else if (n == 1 && (c < 0x20 || c == 0x7F)) {
      append_escaped(out, c);
      i += 1;
    } else if (n == 2 && c == 0xC2 && static_cast<unsigned char>(text[i + 1]) < 0xA0) {
      append_escaped(out, static_cast<unsigned char>(text[i + 1]));  // a C1 control character
      i += 2;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
    ++chars;
  }
  out += '"';
  return out;
}

std::string shown_in_listing(std::string_view text, std::size_t max_chars) {
  const std::string quoted = quoted_for_message(text, max_chars);
  // Unchanged by quoting (only the two quotes added): plain text, shown as it is.
  if (quoted.size() == text.size() + 2 && text.find('"') == std::string_view::npos) {
    return std::string(text);
  }
  return quoted;
}

}  // namespace seegrasp
