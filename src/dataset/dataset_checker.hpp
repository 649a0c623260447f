#pragma once
// Internal: the checks the reader makes on each HDF5 dataset of a file before trusting it — its
// dtype, its shape, and a storage that accounts for the data the shape claims (so that a small or
// damaged file cannot make the reader allocate for, or libhdf5 read past, what is not there).
// Every call needs the HDF5 lock held (hdf5.hpp). Failures are FormatErrors naming the file and
// the object.
#include <cstdint>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "hdf5.hpp"
#include "seegrasp/dataset/reader.hpp"

namespace seegrasp::dataset::detail {

// The element types the layout uses.
enum class Kind { Uint8, Float32, Float64 };
const char* kind_name(Kind kind);  // "uint8", ...
bool type_is(hid_t type, Kind kind);

// What the reader learned about a dataset's storage.
struct Storage {
  H5D_layout_t layout = H5D_CONTIGUOUS;
  std::vector<hsize_t> chunk;  // chunked only
  int filters = 0;
  // The filters the reader can undo itself on raw chunks: none, deflate, Fletcher-32, or deflate
  // then Fletcher-32 (what the writer uses). `deflate`/`fletcher32` say which of them are there.
  bool own_filters = false;
  bool deflate = false;
  unsigned deflate_level = 0;
  // Fletcher-32 is the last filter: every stored chunk ends with a checksum of the bytes before it
  // (whatever other filters made them), which the reader can verify on raw chunks.
  bool fletcher32 = false;
  std::vector<std::string> filter_names;
};

struct ShapeRule {
  std::vector<std::int64_t> dims;  // -1: any size (the caller checks it)
  std::string text;                // "(N, 4)" for messages
};

class DatasetChecker {
 public:
  DatasetChecker(std::string_view file, std::uint64_t file_bytes, const ReaderOptions& options)
      : file_(file), file_bytes_(file_bytes), options_(options) {}

  // Opens group_path/relative as a dataset of `kind` and `rule`; returns it with its dims. Checks
  // its storage too, unless `storage` is given: then the caller checks other things first and
  // calls check_storage itself.
  Hid open(hid_t group, const std::string& group_path, std::string_view relative, Kind kind,
           const ShapeRule& rule, std::vector<hsize_t>& dims, Storage* storage = nullptr) const;

  // The storage must account for the data the shape claims, so that a small file cannot make
  // the reader believe in (and later allocate for) gigabytes that are not there.
  Storage check_storage(hid_t ds, const std::vector<hsize_t>& dims, const Where& where) const;

  // Every group and dataset the reader uses goes through here (open() adds its datasets):
  // refuses an object met under a second name (ObjectRegistry).
  void add_object(hid_t object, const Where& where) const { objects_.add(object, where); }

  // The datasets checked so far that hold data but no Fletcher-32 checksum, by their path below
  // the demo group ("obs/current_image", "states/time"; the object path for others).
  const std::set<std::string>& without_checksum() const { return without_checksum_; }

 private:
  Storage check_storage(hid_t ds, const std::vector<hsize_t>& dims, std::size_t element_size,
                        const Where& where) const;
  // check_storage's steps for contiguous and chunked layouts.
  void check_contiguous(hid_t ds, hid_t dcpl, const std::vector<hsize_t>& dims, std::uint64_t bytes,
                        const Where& where) const;
  void check_chunked(hid_t ds, hid_t dcpl, const std::vector<hsize_t>& dims,
                     std::size_t element_size, const Where& where, Storage& s) const;
  void check_chunks_fit(hid_t ds, const std::vector<hsize_t>& dims,
                        const std::vector<hsize_t>& chunk, const Where& where) const;
  std::uint64_t count_chunks(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& chunk,
                             std::size_t element_size, const Where& where) const;
  void read_filters(hid_t dcpl, const Where& where, Storage& s) const;

  std::string_view file_;
  std::uint64_t file_bytes_;
  const ReaderOptions& options_;
  mutable std::set<std::string> without_checksum_;
  mutable ObjectRegistry objects_;
};

// "chunks (1, 96, 96, 3), deflate level 4; chunks read and inflated by seegrasp", for
// Reader::storage_summary(). `direct`: the reader reads and inflates the chunks itself.
std::string describe_storage(const Storage& s, bool direct);

}  // namespace seegrasp::dataset::detail
