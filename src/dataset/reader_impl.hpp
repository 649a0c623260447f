#pragma once
// Internal: the state of an open Reader, shared by reader.cpp (opening, reading samples) and
// reader_validation.cpp (the checks made once, at open). Not installed.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "chunk_cache.hpp"
#include "dataset_checker.hpp"
#include "hdf5.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::dataset {

namespace detail {

// A value from the file, quoted for a message: cut and escaped (core/untrusted_text.hpp).
inline std::string in_quotes(std::string_view s) { return quoted_for_message(s); }

// Reader::datasets_without_checksum()'s entry for a file in the HDF5 format before 1.8.
inline constexpr std::string_view kMetadataWithoutChecksum = "metadata (HDF5 format before 1.8)";

// What the reader keeps of one demonstration after validating it.
struct DemoEntry {
  DemoInfo info;
  std::string group_path;      // "/data/demo_<i>"
  std::vector<float> actions;  // N × 4
  std::vector<float> yaw_actions;  // N, or empty in a dataset without yaw
  bool direct = false;         // chunks (k, H, W, C), Storage::own_filters: read and undone here
  Storage storage;             // of the images
  hsize_t chunk_images = 1;    // images per chunk (1 when chunks do not hold whole images)
};

}  // namespace detail

struct Reader::Impl {
  std::string name;
  ReaderOptions options;
  std::filesystem::path path;  // empty for a file image (Reader::from_memory)
  std::uint64_t file_bytes = 0;
  detail::Hid file;

  ImageFormat image;
  std::uint64_t total = 0;
  std::string env_args;
  std::vector<std::string> action_names;
  std::array<double, kActionDim> action_min{};
  std::array<double, kActionDim> action_max{};
  double yaw_rate_limit = 0.0;  // rad/s; 0: no yaw labels
  std::vector<detail::DemoEntry> demos;  // sorted by demo index
  std::vector<DemoInfo> infos;
  std::vector<std::pair<std::string, std::vector<std::uint32_t>>> splits;
  std::string storage;
  std::set<std::string> without_checksum;  // DatasetChecker::without_checksum() and masks
  bool metadata_checksummed = false;       // the file's format is 1.8 or later

  // Open image datasets, least recently used evicted first. Guarded by the HDF5 lock.
  struct OpenImages {
    std::size_t pos;
    detail::Hid dataset;
    std::uint64_t used;
  };
  mutable std::vector<OpenImages> open_images;
  mutable std::uint64_t clock = 0;

  mutable detail::ChunkCache cache;  // decompressed chunks (and target images)

  Impl(std::string name, ReaderOptions options)
      : name(std::move(name)), options(std::move(options)), cache(this->options.cache_bytes) {}
  ~Impl() {
    auto lock = detail::lock_hdf5();
    open_images.clear();
    file.reset();
  }

  detail::Where where(std::string_view object = {}) const { return {name, object}; }

  // Opens a file (`path`) or a file image (`bytes`) and validates it.
  static std::unique_ptr<Impl> open(std::string name, ReaderOptions options,
                                    const std::filesystem::path* path, std::string_view bytes);
  // The checks at open (reader_validation.cpp), in the order validate_file() makes them.
  void validate_file();
  void read_superblock_version();
  detail::Hid open_data_group(const detail::DatasetChecker& checker) const;
  std::int64_t read_root_attributes(hid_t data);  // returns the attribute total
  void read_action_attributes(hid_t data);
  void validate_demos(hid_t data, std::int64_t claimed_total,
                      const detail::DatasetChecker& checker);
  void validate_demo(hid_t data, std::uint32_t index, const detail::DatasetChecker& checker,
                     detail::DemoEntry& entry);
  void validate_images(hid_t group, const detail::DatasetChecker& checker,
                       detail::DemoEntry& entry);
  void check_image_shape(const std::vector<hsize_t>& dims, const detail::Where& w);
  // Opens every per-sample dataset of the demo; returns the actions.
  detail::Hid open_sample_datasets(hid_t group, const detail::DatasetChecker& checker,
                                   const detail::DemoEntry& entry) const;
  void validate_labels(hid_t actions, detail::DemoEntry& entry) const;
  void validate_yaw_labels(hid_t group, const detail::DatasetChecker& checker,
                           detail::DemoEntry& entry) const;
  void validate_masks(const detail::DatasetChecker& checker);
  std::vector<std::uint32_t> read_split(hid_t mask, const std::string& split,
                                        const detail::DatasetChecker& checker);
  std::vector<std::uint32_t> split_indices(const std::vector<std::string>& listed,
                                           const detail::Where& w) const;
  // Every state finite, the time never decreasing; throws FormatError naming the demo.
  void validate_states(const detail::DemoEntry& entry, const DemoStates& states) const;
  DemoStates read_states(std::size_t pos) const;  // HDF5 lock held; checked

  std::size_t position(std::uint32_t demo) const;
  hid_t image_dataset(std::size_t pos) const;  // HDF5 lock held
  void read_image(std::size_t pos, std::uint64_t index, std::uint8_t* dst) const;
  void load_chunk(std::size_t pos, std::uint64_t chunk, std::uint64_t sample,
                  std::vector<std::uint8_t>& out) const;
};

}  // namespace seegrasp::dataset
