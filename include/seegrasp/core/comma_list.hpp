#pragma once
// The items of a comma-separated option value ("policy,ibvs", "sphere,box", "5,25,120,60"), in
// order, as views into `text`. Every comma separates, so "" is one empty item and "a," is "a"
// and "": each parser then refuses an empty item with its own message.
#include <string_view>
#include <vector>

namespace seegrasp {

inline std::vector<std::string_view> comma_list(std::string_view text) {
  std::vector<std::string_view> items;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    if (comma == std::string_view::npos) {
      items.push_back(text.substr(begin));
      return items;
    }
    items.push_back(text.substr(begin, comma - begin));
    begin = comma + 1;
  }
}

}  // namespace seegrasp
