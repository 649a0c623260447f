#pragma once
// Test helpers for the checksum tests: a file's bytes, and everything a Reader gives back of a
// file as one text, to compare a damaged file's reading with the undamaged one's.
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/core/warning.hpp"
#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::dataset::testing {

inline std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Everything a reader can give back of a file, as one text: attributes, masks, labels, every
// image, target and state.
inline std::string everything(const Reader& reader) {
  std::ostringstream out;
  out.precision(17);
  out << reader.env_args() << "|" << reader.total_samples() << "|";
  for (std::size_t a = 0; a < kActionDim; ++a) {
    out << reader.action_names()[a] << reader.action_min()[a] << reader.action_max()[a];
  }
  for (const std::string& split : reader.split_names()) {
    out << split << ":";
    for (const std::uint32_t d : reader.split(split)) out << d << ",";
  }
  const std::size_t bytes = reader.image_format().bytes();
  std::vector<std::uint8_t> image(bytes);
  for (const DemoInfo& d : reader.demos()) {
    out << d.name << d.num_samples << d.ball_radius;
    for (const float v : reader.actions(d.demo)) out << v << ",";
    reader.read_target_image(d.demo, image);
    out.write(reinterpret_cast<const char*>(image.data()), static_cast<std::streamsize>(bytes));
    for (std::uint32_t i = 0; i < d.num_samples; ++i) {
      reader.read_samples(std::vector<SampleRef>{{d.demo, i}}, image, {});
      out.write(reinterpret_cast<const char*>(image.data()), static_cast<std::streamsize>(bytes));
    }
    const DemoStates s = reader.read_states(d.demo);
    for (const auto* v :
         {&s.joint_positions, &s.tcp_pose, &s.camera_pose, &s.ball_position, &s.command, &s.time}) {
      for (const double x : *v) out << x << ",";
    }
  }
  return out.str();
}

// Collects warnings while alive.
class WarningsCaught {
 public:
  WarningsCaught() {
    previous_ = set_warning_handler([this](const std::string& m) { messages_.push_back(m); });
  }
  ~WarningsCaught() { set_warning_handler(std::move(previous_)); }
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  WarningHandler previous_;
  std::vector<std::string> messages_;
};

}  // namespace seegrasp::dataset::testing
