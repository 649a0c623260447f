#include "seegrasp/dataset/reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <list>
#include <sstream>
#include <unordered_map>

#include "deflate.hpp"
#include "hdf5.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::dataset {
namespace fs = std::filesystem;
using detail::check_id;
using detail::check_rc;
using detail::describe_dims;
using detail::describe_type;
using detail::Fault;
using detail::Hid;
using detail::throw_format;
using detail::Where;

namespace {

constexpr std::size_t kMaxMaskEntries = 1024;  // masks under /mask
constexpr std::size_t kMaxNameBytes = 256;     // one fixed-length demo name in a mask
constexpr std::uint64_t kTargetKey = std::numeric_limits<std::uint64_t>::max();

std::string in_quotes(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out.push_back('"');
  out.append(s);
  out.push_back('"');
  return out;
}

// Multiplies with a check, for sizes computed from a file's claims.
bool mul_overflows(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return true;
  out = a * b;
  return false;
}

std::uint64_t element_count(const std::vector<hsize_t>& dims, const Where& where) {
  std::uint64_t n = 1;
  for (const hsize_t d : dims) {
    if (mul_overflows(n, d, n)) throw_format(where, "claims " + describe_dims(dims) + " elements");
  }
  return n;
}

// ---- attributes ---------------------------------------------------------------------------

Hid open_attribute(hid_t object, const char* name, const Where& where) {
  const htri_t exists = H5Aexists(object, name);
  if (exists < 0)
    detail::throw_hdf5(Fault::Format, where.file, where.object, "cannot list attributes");
  if (exists == 0) throw_format(where, std::string("has no attribute ") + name);
  return Hid(check_id(H5Aopen(object, name, H5P_DEFAULT), Fault::Format, where,
                      std::string("cannot open attribute ") + name));
}

// Element count of an attribute, requiring a scalar or a 1-D array.
std::uint64_t attribute_count(hid_t attr, const char* name, const Where& where) {
  Hid space(check_id(H5Aget_space(attr), Fault::Format, where, "cannot read an attribute"));
  const std::vector<hsize_t> dims = detail::dataspace_dims(space.get(), where);
  if (dims.size() > 1) {
    throw_format(where, std::string("attribute ") + name + " has shape " + describe_dims(dims) +
                            ", expected a scalar or a 1-D array");
  }
  return dims.empty() ? 1 : dims[0];
}

H5T_class_t attribute_class(hid_t attr, const Where& where, std::string* description) {
  Hid type(check_id(H5Aget_type(attr), Fault::Format, where, "cannot read an attribute type"));
  if (description != nullptr) *description = describe_type(type.get());
  return H5Tget_class(type.get());
}

std::int64_t read_int_attribute(hid_t object, const char* name, const Where& where) {
  Hid attr = open_attribute(object, name, where);
  std::string found;
  if (attribute_class(attr.get(), where, &found) != H5T_INTEGER) {
    throw_format(where,
                 std::string("attribute ") + name + " is " + found + ", expected an integer");
  }
  const std::uint64_t count = attribute_count(attr.get(), name, where);
  if (count != 1) {
    throw_format(where, std::string("attribute ") + name + " has " + std::to_string(count) +
                            " values, expected 1");
  }
  std::int64_t value = 0;
  check_rc(H5Aread(attr.get(), H5T_NATIVE_INT64, &value), Fault::Format, where,
           std::string("cannot read attribute ") + name);
  return value;
}

std::vector<double> read_float_attribute(hid_t object, const char* name, std::size_t count,
                                         const Where& where) {
  Hid attr = open_attribute(object, name, where);
  std::string found;
  const H5T_class_t cls = attribute_class(attr.get(), where, &found);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) {
    throw_format(where, std::string("attribute ") + name + " is " + found + ", expected numbers");
  }
  const std::uint64_t n = attribute_count(attr.get(), name, where);
  if (n != count) {
    throw_format(where, std::string("attribute ") + name + " has " + std::to_string(n) +
                            " values, expected " + std::to_string(count));
  }
  std::vector<double> values(count);
  check_rc(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, values.data()), Fault::Format, where,
           std::string("cannot read attribute ") + name);
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream out;
      out << "attribute " << name << "[" << i << "] = " << values[i]
          << ", expected a finite number";
      throw_format(where, out.str());
    }
  }
  return values;
}

// Strings from a string-typed attribute or dataset, fixed-length only, bounded by `max_bytes` in
// all. `read(mem_type, buffer)` performs the H5Aread/H5Dread. Variable-length strings are
// refused before anything is read: their bytes live in HDF5's global heap, and libhdf5 1.10's
// global-heap parser crashes (SEGV in H5HG_read) and hangs on corrupt files, as fuzzing showed.
// The writer stores fixed-length strings, as robomimic does for its masks.
template <typename ReadFn>
std::vector<std::string> read_strings(hid_t file_type, std::uint64_t count, std::size_t max_bytes,
                                      const Where& where, std::string_view what, ReadFn read) {
  const htri_t variable = H5Tis_variable_str(file_type);
  check_rc(variable, Fault::Format, where, "cannot read a string type");
  if (variable > 0) {
    throw_format(where, std::string(what) +
                            " is a variable-length string, expected fixed-length strings (from "
                            "h5py: numpy.bytes_ or dtype \"S\")");
  }
  const std::size_t width = H5Tget_size(file_type);
  std::uint64_t bytes = 0;
  if (width == 0 || mul_overflows(count, width, bytes) || bytes > max_bytes) {
    throw_format(where, std::string(what) + ": " + std::to_string(count) + " strings of " +
                            std::to_string(width) + " bytes exceed the limit of " +
                            std::to_string(max_bytes) + " bytes");
  }
  Hid mem(check_id(H5Tcopy(H5T_C_S1), Fault::Format, where, "cannot make a string type"));
  check_rc(H5Tset_cset(mem.get(), H5Tget_cset(file_type)), Fault::Format, where, "string type");
  check_rc(H5Tset_size(mem.get(), width), Fault::Format, where, "string type");
  const H5T_str_t pad = H5Tget_strpad(file_type);
  check_rc(H5Tset_strpad(mem.get(), pad), Fault::Format, where, "string type");
  std::vector<char> buffer(static_cast<std::size_t>(bytes));
  check_rc(read(mem.get(), buffer.data()), Fault::Format, where,
           std::string("cannot read ") + std::string(what));
  std::vector<std::string> out;
  for (std::uint64_t i = 0; i < count; ++i) {
    const char* begin = buffer.data() + i * width;
    std::size_t length = 0;
    while (length < width && begin[length] != '\0') ++length;
    if (pad == H5T_STR_SPACEPAD) {
      while (length > 0 && begin[length - 1] == ' ') --length;
    }
    out.emplace_back(begin, length);
  }
  return out;
}

std::vector<std::string> read_string_attribute(hid_t object, const char* name,
                                               std::size_t max_bytes, const Where& where) {
  Hid attr = open_attribute(object, name, where);
  Hid type(check_id(H5Aget_type(attr.get()), Fault::Format, where, "cannot read an attribute"));
  if (H5Tget_class(type.get()) != H5T_STRING) {
    throw_format(where, std::string("attribute ") + name + " is " + describe_type(type.get()) +
                            ", expected a string");
  }
  const std::uint64_t count = attribute_count(attr.get(), name, where);
  return read_strings(type.get(), count, max_bytes, where, std::string("attribute ") + name,
                      [&](hid_t mem, void* buffer) { return H5Aread(attr.get(), mem, buffer); });
}

std::string read_one_string_attribute(hid_t object, const char* name, std::size_t max_bytes,
                                      const Where& where) {
  std::vector<std::string> values = read_string_attribute(object, name, max_bytes, where);
  if (values.size() != 1) {
    throw_format(where, std::string("attribute ") + name + " holds " +
                            std::to_string(values.size()) + " strings, expected 1");
  }
  return std::move(values[0]);
}

// ---- links ---------------------------------------------------------------------------------

herr_t collect_link(hid_t /*group*/, const char* name, const H5L_info_t* /*info*/, void* data) {
  auto* names = static_cast<std::vector<std::string>*>(data);
  try {
    names->emplace_back(name);
  } catch (...) {
    return -1;  // no exception may cross HDF5's C frames
  }
  return 0;
}

std::vector<std::string> list_links(hid_t group, std::uint64_t max_links, const Where& where) {
  H5G_info_t info{};
  check_rc(H5Gget_info(group, &info), Fault::Format, where, "cannot list the group");
  if (info.nlinks > max_links) {
    throw_format(where, "holds " + std::to_string(info.nlinks) +
                            " objects, more than the limit of " + std::to_string(max_links));
  }
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(info.nlinks));
  hsize_t position = 0;
  check_rc(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &position, collect_link, &names),
           Fault::Format, where, "cannot list the group");
  return names;
}

bool link_exists(hid_t group, std::string_view relative, const Where& where) {
  // H5Lexists fails (rather than answering no) when an intermediate group is missing, so test
  // the path one component at a time.
  std::size_t slash = 0;
  while (true) {
    slash = relative.find('/', slash);
    const std::string prefix(relative.substr(0, slash));
    const htri_t exists = H5Lexists(group, prefix.c_str(), H5P_DEFAULT);
    if (exists < 0) detail::throw_hdf5(Fault::Format, where.file, where.object, "cannot look up");
    if (exists == 0) return false;
    if (slash == std::string_view::npos) return true;
    ++slash;
  }
}

// ---- datasets ------------------------------------------------------------------------------

enum class Kind { Uint8, Float32, Float64 };

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::Uint8:
      return "uint8";
    case Kind::Float32:
      return "float32";
    case Kind::Float64:
      return "float64";
  }
  return "?";
}

bool type_is(hid_t type, Kind kind) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  switch (kind) {
    case Kind::Uint8:
      return cls == H5T_INTEGER && size == 1 && H5Tget_sign(type) == H5T_SGN_NONE;
    case Kind::Float32:
      return cls == H5T_FLOAT && size == 4;
    case Kind::Float64:
      return cls == H5T_FLOAT && size == 8;
  }
  return false;
}

// What the reader learned about a dataset's storage.
struct Storage {
  H5D_layout_t layout = H5D_CONTIGUOUS;
  std::vector<hsize_t> chunk;  // chunked only
  int filters = 0;
  bool deflate_only = false;  // exactly one filter, deflate
  unsigned deflate_level = 0;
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
           const ShapeRule& rule, std::vector<hsize_t>& dims, Storage* storage = nullptr) const {
    const std::string object = group_path + "/" + std::string(relative);
    const Where where{file_, object};
    const std::string expected = std::string(kind_name(kind)) + " " + rule.text;
    if (!link_exists(group, relative, where))
      throw_format(where, "missing (expected " + expected + ")");
    Hid ds(H5Dopen2(group, std::string(relative).c_str(), H5P_DEFAULT));
    if (!ds) detail::throw_hdf5(Fault::Format, file_, object, "expected a dataset " + expected);
    Hid type(check_id(H5Dget_type(ds.get()), Fault::Format, where, "cannot read the dtype"));
    if (!type_is(type.get(), kind)) {
      throw_format(where,
                   "has dtype " + describe_type(type.get()) + ", expected " + kind_name(kind));
    }
    Hid space(check_id(H5Dget_space(ds.get()), Fault::Format, where, "cannot read the shape"));
    dims = detail::dataspace_dims(space.get(), where);
    bool match = dims.size() == rule.dims.size();
    for (std::size_t i = 0; match && i < dims.size(); ++i) {
      match = rule.dims[i] < 0 || dims[i] == static_cast<hsize_t>(rule.dims[i]);
    }
    if (!match) throw_format(where, "has shape " + describe_dims(dims) + ", expected " + rule.text);
    if (storage == nullptr) check_storage(ds.get(), dims, where);
    return ds;
  }

  // The storage must account for the data the shape claims, so that a small file cannot make
  // the reader believe in (and later allocate for) gigabytes that are not there.
  Storage check_storage(hid_t ds, const std::vector<hsize_t>& dims, const Where& where) const {
    Hid type(check_id(H5Dget_type(ds), Fault::Format, where, "cannot read the dtype"));
    return check_storage(ds, dims, H5Tget_size(type.get()), where);
  }

 private:
  Storage check_storage(hid_t ds, const std::vector<hsize_t>& dims, std::size_t element_size,
                        const Where& where) const {
    Storage s;
    Hid dcpl(check_id(H5Dget_create_plist(ds), Fault::Format, where, "cannot read the layout"));
    s.layout = H5Pget_layout(dcpl.get());
    std::uint64_t bytes = 0;
    if (mul_overflows(element_count(dims, where), element_size, bytes)) {
      throw_format(where, "claims more than 2^64 bytes");
    }
    switch (s.layout) {
      case H5D_CONTIGUOUS: {
        const hsize_t stored = H5Dget_storage_size(ds);
        if (stored != bytes) {
          throw_format(where, "stores " + std::to_string(stored) + " bytes, expected " +
                                  std::to_string(bytes) + " for shape " + describe_dims(dims) +
                                  " (never written or truncated)");
        }
        const haddr_t offset = H5Dget_offset(ds);
        if (bytes > 0 &&
            (offset == HADDR_UNDEF || offset > file_bytes_ || bytes > file_bytes_ - offset)) {
          throw_format(where, "its " + std::to_string(bytes) +
                                  " bytes lie beyond the end of the file (truncated?)");
        }
        break;
      }
      case H5D_COMPACT: {
        // The data sit in the object header; libhdf5 1.10 copies `bytes` out of it without
        // checking that the header holds that many (a fuzzed file made it read out of bounds).
        const hsize_t stored = H5Dget_storage_size(ds);
        if (stored != bytes) {
          throw_format(where, "compact storage holds " + std::to_string(stored) +
                                  " bytes, expected " + std::to_string(bytes) + " for shape " +
                                  describe_dims(dims));
        }
        break;
      }
      case H5D_CHUNKED: {
        const int rank = H5Pget_chunk(dcpl.get(), 0, nullptr);
        if (rank != static_cast<int>(dims.size())) {
          throw_format(where, "has chunks of rank " + std::to_string(rank) + " for shape " +
                                  describe_dims(dims));
        }
        s.chunk.resize(dims.size());
        check_rc(H5Pget_chunk(dcpl.get(), rank, s.chunk.data()), Fault::Format, where,
                 "cannot read the chunk shape");
        // Chunks may outgrow an extendible axis, never a fixed one: libhdf5 1.10 trusts that and
        // copies out of bounds otherwise (a fuzzed file with a (32, 8224, 3) chunk for a
        // (32, 32, 3) image made it crash).
        std::vector<hsize_t> max_dims(dims.size());
        {
          Hid space(check_id(H5Dget_space(ds), Fault::Format, where, "cannot read the shape"));
          check_rc(H5Sget_simple_extent_dims(space.get(), nullptr, max_dims.data()), Fault::Format,
                   where, "cannot read the shape");
        }
        for (std::size_t i = 0; i < dims.size(); ++i) {
          if (max_dims[i] != H5S_UNLIMITED && (max_dims[i] < dims[i] || s.chunk[i] > max_dims[i])) {
            throw_format(where, "has chunks " + describe_dims(s.chunk) +
                                    " larger than its fixed shape " + describe_dims(max_dims));
          }
        }
        std::uint64_t chunk_bytes = element_size;
        std::uint64_t chunks = 1;
        for (std::size_t i = 0; i < dims.size(); ++i) {
          if (s.chunk[i] == 0) throw_format(where, "has a chunk dimension of 0");
          if (mul_overflows(chunk_bytes, s.chunk[i], chunk_bytes) ||
              chunk_bytes > options_.max_chunk_bytes) {
            throw_format(where, "has chunks " + describe_dims(s.chunk) + " of more than " +
                                    std::to_string(options_.max_chunk_bytes) + " bytes");
          }
          const std::uint64_t along = dims[i] / s.chunk[i] + (dims[i] % s.chunk[i] != 0);
          if (mul_overflows(chunks, along, chunks)) throw_format(where, "claims too many chunks");
        }
        hsize_t written = 0;
        // HDF5 1.10 needs the dataset's own dataspace here (H5S_ALL is refused).
        Hid space(check_id(H5Dget_space(ds), Fault::Format, where, "cannot read the shape"));
        check_rc(H5Dget_num_chunks(ds, space.get(), &written), Fault::Format, where,
                 "cannot count the chunks");
        if (written != chunks) {
          throw_format(where, "has " + std::to_string(written) + " of its " +
                                  std::to_string(chunks) + " chunks written (incomplete file)");
        }
        s.filters = H5Pget_nfilters(dcpl.get());
        check_rc(s.filters, Fault::Format, where, "cannot read the filters");
        for (int i = 0; i < s.filters; ++i) {
          unsigned flags = 0;
          unsigned config = 0;
          std::size_t cd_count = 8;
          unsigned cd[8] = {};
          char filter_name[64] = {};
          const H5Z_filter_t id =
              H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &cd_count, cd,
                             sizeof filter_name, filter_name, &config);
          if (id < 0)
            detail::throw_hdf5(Fault::Format, file_, where.object, "cannot read a filter");
          if (H5Zfilter_avail(id) <= 0) {
            throw_format(where, "is compressed with filter " + std::to_string(id) + " (" +
                                    filter_name + "), which this HDF5 build does not have");
          }
          if (id == H5Z_FILTER_DEFLATE && s.filters == 1) {
            s.deflate_only = true;
            s.deflate_level = cd_count > 0 ? cd[0] : 0;
          }
          s.filter_names.emplace_back(id == H5Z_FILTER_DEFLATE   ? "deflate"
                                      : id == H5Z_FILTER_SHUFFLE ? "shuffle"
                                                                 : filter_name);
        }
        break;
      }
      case H5D_VIRTUAL:
        break;  // a view onto other files (sharded datasets); bounded by the reader's limits
      default:
        throw_format(where, "has an unknown storage layout");
    }
    return s;
  }

  std::string_view file_;
  std::uint64_t file_bytes_;
  const ReaderOptions& options_;
};

std::string describe_storage(const Storage& s, bool direct) {
  std::ostringstream out;
  if (s.layout == H5D_CHUNKED) {
    out << "chunks " << describe_dims(s.chunk);
    if (s.filters == 0) out << ", uncompressed";
    for (std::size_t i = 0; i < s.filter_names.size(); ++i) {
      out << (i ? " + " : ", ") << s.filter_names[i];
      if (s.filter_names[i] == "deflate" && s.deflate_only) out << " level " << s.deflate_level;
    }
    out << (direct ? "; chunks read and inflated by seegrasp" : "; read through HDF5");
  } else if (s.layout == H5D_CONTIGUOUS) {
    out << "contiguous, uncompressed";
  } else if (s.layout == H5D_VIRTUAL) {
    out << "virtual dataset";
  } else {
    out << "compact";
  }
  return out.str();
}

struct DemoEntry {
  DemoInfo info;
  std::string group_path;      // "/data/demo_<i>"
  std::vector<float> actions;  // N × 4
  bool direct = false;         // chunks (k, H, W, C), deflate or no filter: read and inflate here
  bool deflated = false;
  hsize_t chunk_images = 1;  // images per chunk (1 when chunks do not hold whole images)
};

struct KeyHash {
  std::size_t operator()(const std::pair<std::size_t, std::uint64_t>& k) const {
    return std::hash<std::uint64_t>()(k.second * 0x9e3779b97f4a7c15ULL ^ k.first);
  }
};

}  // namespace

void ReaderOptions::validate() const {
  constexpr std::string_view where = "ReaderOptions";
  check::in_range(where, "open_datasets", open_datasets, 1, 1 << 20);
  check::in_range(where, "max_image_side", max_image_side, 1, 1 << 16);
  if (max_samples_per_demo == 0) check::fail(where, "max_samples_per_demo", 0, ">= 1");
  if (max_demos == 0) check::fail(where, "max_demos", 0, ">= 1");
  if (max_chunk_bytes == 0) check::fail(where, "max_chunk_bytes", 0, ">= 1");
  if (max_attribute_bytes == 0) check::fail(where, "max_attribute_bytes", 0, ">= 1");
}

struct Reader::Impl {
  std::string name;
  ReaderOptions options;
  std::uint64_t file_bytes = 0;
  Hid file;

  ImageFormat image;
  std::uint64_t total = 0;
  std::string env_args;
  std::vector<std::string> action_names;
  std::array<double, kActionDim> action_min{};
  std::array<double, kActionDim> action_max{};
  std::vector<DemoEntry> demos;  // sorted by demo index
  std::vector<DemoInfo> infos;
  std::vector<std::pair<std::string, std::vector<std::uint32_t>>> splits;
  std::string storage;

  // Open image datasets, least recently used evicted first. Guarded by the HDF5 lock.
  struct OpenImages {
    std::size_t pos;
    Hid dataset;
    std::uint64_t used;
  };
  mutable std::vector<OpenImages> open_images;
  mutable std::uint64_t clock = 0;

  // Decompressed chunks. Guarded by cache_mutex.
  struct Cached {
    std::pair<std::size_t, std::uint64_t> key;
    std::vector<std::uint8_t> bytes;
  };
  mutable std::mutex cache_mutex;
  mutable std::list<Cached> lru;  // front: most recent
  mutable std::unordered_map<std::pair<std::size_t, std::uint64_t>, std::list<Cached>::iterator,
                             KeyHash>
      cached;
  mutable std::size_t cached_bytes = 0;

  ~Impl() {
    auto lock = detail::lock_hdf5();
    open_images.clear();
    file.reset();
  }

  Where where(std::string_view object = {}) const { return Where{name, object}; }

  // Opens a file (`path`) or a file image (`bytes`) and validates it.
  static std::unique_ptr<Impl> open(std::string name, ReaderOptions options, const fs::path* path,
                                    std::string_view bytes);
  void validate_file();
  void validate_demo(hid_t data, std::uint32_t index, const DatasetChecker& checker,
                     DemoEntry& entry);
  void validate_masks();

  std::size_t position(std::uint32_t demo) const;
  hid_t image_dataset(std::size_t pos) const;  // HDF5 lock held
  bool from_cache(const std::pair<std::size_t, std::uint64_t>& key, std::size_t offset,
                  std::size_t size, std::uint8_t* dst) const;
  void to_cache(const std::pair<std::size_t, std::uint64_t>& key,
                const std::vector<std::uint8_t>& bytes) const;
  void read_image(std::size_t pos, std::uint64_t index, std::uint8_t* dst) const;
  void load_chunk(std::size_t pos, std::uint64_t chunk, std::uint64_t sample,
                  std::vector<std::uint8_t>& out) const;
};

void Reader::Impl::validate_file() {
  const Where root = where("/");
  if (H5Lexists(file.get(), "data", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    std::string found;
    try {
      const std::vector<std::string> top = list_links(file.get(), 1u << 20, root);
      for (std::size_t i = 0; i < top.size() && i < 8; ++i) found += (i ? ", " : "") + top[i];
      if (top.size() > 8) found += ", ...";
    } catch (const Error&) {
      found = "?";
    }
    throw FormatError(name + ": not a seegrasp dataset: no group /data (top level holds: " +
                      (found.empty() ? std::string("nothing") : found) + ")");
  }
  const Where wdata = where("/data");
  Hid data(H5Gopen2(file.get(), "data", H5P_DEFAULT));
  if (!data) detail::throw_hdf5(Fault::Format, name, "/data", "expected a group");

  if (H5Aexists(data.get(), "format") <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw FormatError(name + ": not a seegrasp dataset: /data has no attribute format (expected " +
                      in_quotes(kFormat) + ")");
  }
  const std::string format = read_one_string_attribute(data.get(), "format", kMaxNameBytes, wdata);
  if (format != kFormat) {
    throw FormatError(name + ": not a seegrasp dataset: /data attribute format = " +
                      in_quotes(format) + ", expected " + in_quotes(kFormat));
  }
  const std::int64_t version = read_int_attribute(data.get(), "version", wdata);
  if (version != kVersion) {
    throw_format(wdata, "version = " + std::to_string(version) + ", this reader reads version " +
                            std::to_string(kVersion) +
                            (version > kVersion ? " (written by a newer seegrasp?)" : ""));
  }
  const std::int64_t claimed_total = read_int_attribute(data.get(), "total", wdata);
  if (claimed_total < 0)
    throw_format(wdata, "total = " + std::to_string(claimed_total) + ", expected >= 0");
  env_args = read_one_string_attribute(data.get(), "env_args", options.max_attribute_bytes, wdata);
  action_names =
      read_string_attribute(data.get(), "action_names", kMaxNameBytes * kActionDim, wdata);
  if (action_names.size() != kActionDim) {
    throw_format(wdata, "attribute action_names holds " + std::to_string(action_names.size()) +
                            " names, expected 4");
  }
  const std::vector<double> lo = read_float_attribute(data.get(), "action_min", kActionDim, wdata);
  const std::vector<double> hi = read_float_attribute(data.get(), "action_max", kActionDim, wdata);
  for (std::size_t i = 0; i < kActionDim; ++i) {
    action_min[i] = lo[i];
    action_max[i] = hi[i];
    if (!(lo[i] < hi[i])) {
      std::ostringstream out;
      out << "action_min[" << i << "] = " << lo[i] << " is not below action_max[" << i
          << "] = " << hi[i] << " (" << action_names[i] << ")";
      throw_format(wdata, out.str());
    }
  }

  // Demonstrations.
  std::vector<std::pair<std::uint32_t, std::string>> found;
  for (std::string& link : list_links(data.get(), options.max_demos, wdata)) {
    const std::optional<std::uint32_t> index = parse_demo_name(link);
    if (!index) {
      throw_format(wdata, "holds " + in_quotes(link) + ", expected only groups named demo_<i>");
    }
    found.emplace_back(*index, std::move(link));
  }
  if (found.empty()) throw_format(wdata, "holds no demonstrations");
  std::sort(found.begin(), found.end());
  DatasetChecker checker(name, file_bytes, options);
  demos.resize(found.size());
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    validate_demo(data.get(), found[i].first, checker, demos[i]);
    sum += demos[i].info.num_samples;
  }
  if (sum != static_cast<std::uint64_t>(claimed_total)) {
    throw_format(wdata, "total = " + std::to_string(claimed_total) + ", but the demos hold " +
                            std::to_string(sum) + " samples");
  }
  total = sum;
  infos.reserve(demos.size());
  for (const auto& d : demos) infos.push_back(d.info);

  validate_masks();
}

void Reader::Impl::validate_demo(hid_t data, std::uint32_t index, const DatasetChecker& checker,
                                 DemoEntry& entry) {
  entry.info.demo = index;
  entry.info.name = demo_name(index);
  entry.group_path = "/data/" + entry.info.name;
  const Where wg = where(entry.group_path);
  Hid group(H5Gopen2(data, entry.info.name.c_str(), H5P_DEFAULT));
  if (!group) detail::throw_hdf5(Fault::Format, name, entry.group_path, "expected a group");

  const std::int64_t n = read_int_attribute(group.get(), "num_samples", wg);
  if (n < 1 || static_cast<std::uint64_t>(n) > options.max_samples_per_demo) {
    throw_format(wg, "num_samples = " + std::to_string(n) + ", expected 1 .. " +
                         std::to_string(options.max_samples_per_demo));
  }
  entry.info.num_samples = static_cast<std::uint64_t>(n);
  entry.info.ball_radius = read_float_attribute(group.get(), "ball_radius", 1, wg)[0];
  if (!(entry.info.ball_radius > 0)) {
    std::ostringstream out;
    out << "ball_radius = " << entry.info.ball_radius << " m, expected > 0";
    throw_format(wg, out.str());
  }

  const std::string ns = std::to_string(n);
  std::vector<hsize_t> dims;
  // Images: the first demo fixes H, W, C; every other demo must agree.
  Storage s;
  {
    Hid ds =
        checker.open(group.get(), entry.group_path, kCurrentImage, Kind::Uint8,
                     {{n, -1, -1, -1}, "(" + ns + ", H, W, C) with N = num_samples"}, dims, &s);
    const std::string object = entry.group_path + "/" + std::string(kCurrentImage);
    const Where w = where(object);
    const ImageFormat found{static_cast<int>(std::min<hsize_t>(dims[1], 1u << 30)),
                            static_cast<int>(std::min<hsize_t>(dims[2], 1u << 30)),
                            static_cast<int>(std::min<hsize_t>(dims[3], 1u << 30))};
    if (image.bytes() == 0) {
      if (found.height < 1 || found.height > options.max_image_side || found.width < 1 ||
          found.width > options.max_image_side) {
        throw_format(w, "has images of " + std::to_string(dims[1]) + " x " +
                            std::to_string(dims[2]) + " pixels, expected 1 .. " +
                            std::to_string(options.max_image_side) + " a side");
      }
      if (found.channels != 1 && found.channels != 3) {
        throw_format(w, "has " + std::to_string(dims[3]) + " channels, expected 1 or 3");
      }
      image = found;
    } else if (!(found == image)) {
      throw_format(w, "has images of shape " + describe_dims({dims[1], dims[2], dims[3]}) +
                          ", expected " +
                          describe_dims({hsize_t(image.height), hsize_t(image.width),
                                         hsize_t(image.channels)}) +
                          " as in " + demos.front().info.name);
    }
    s = checker.check_storage(ds.get(), dims, w);
    const bool whole_images = s.layout == H5D_CHUNKED && s.chunk[1] == dims[1] &&
                              s.chunk[2] == dims[2] && s.chunk[3] == dims[3];
    entry.chunk_images = whole_images ? s.chunk[0] : 1;
    entry.direct = whole_images && (s.filters == 0 || s.deflate_only);
    entry.deflated = s.deflate_only;
    if (storage.empty()) storage = describe_storage(s, entry.direct);  // as the first demo has it
  }
  const std::vector<std::int64_t> hwc = {image.height, image.width, image.channels};
  const std::string hwc_text =
      describe_dims({hsize_t(image.height), hsize_t(image.width), hsize_t(image.channels)});
  checker.open(group.get(), entry.group_path, kTargetImage, Kind::Uint8, {hwc, hwc_text}, dims);

  const auto rows = [&](std::size_t width) {
    return ShapeRule{{n, static_cast<std::int64_t>(width)},
                     "(" + ns + ", " + std::to_string(width) + ")"};
  };
  Hid actions =
      checker.open(group.get(), entry.group_path, kActions, Kind::Float32, rows(kActionDim), dims);
  checker.open(group.get(), entry.group_path, kJointPositions, Kind::Float64, rows(kJointDim),
               dims);
  checker.open(group.get(), entry.group_path, kTcpPose, Kind::Float64, rows(kPoseDim), dims);
  checker.open(group.get(), entry.group_path, kCameraPose, Kind::Float64, rows(kPoseDim), dims);
  checker.open(group.get(), entry.group_path, kBallPosition, Kind::Float64, rows(kBallPositionDim),
               dims);
  checker.open(group.get(), entry.group_path, kCommand, Kind::Float64, rows(kCommandDim), dims);
  checker.open(group.get(), entry.group_path, kTime, Kind::Float64, {{n}, "(" + ns + ",)"}, dims);

  // The labels: small, needed for every batch, and worth checking before any training starts.
  const std::string object = entry.group_path + "/" + std::string(kActions);
  const Where wa = where(object);
  entry.actions.resize(static_cast<std::size_t>(n) * kActionDim);
  check_rc(
      H5Dread(actions.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, entry.actions.data()),
      Fault::Format, wa, "cannot read the labels");
  for (std::size_t i = 0; i < entry.actions.size(); ++i) {
    const float v = entry.actions[i];
    if (!(v >= 0.0f && v <= 1.0f)) {
      std::ostringstream out;
      out << "sample " << i / kActionDim << ": label " << action_names[i % kActionDim] << " = " << v
          << ", expected a normalised value in [0, 1]";
      throw_format(wa, out.str());
    }
  }
}

void Reader::Impl::validate_masks() {
  const Where wmask = where("/mask");
  if (H5Lexists(file.get(), "mask", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw_format(wmask, "missing (expected mask/train and mask/valid)");
  }
  Hid mask(H5Gopen2(file.get(), "mask", H5P_DEFAULT));
  if (!mask) detail::throw_hdf5(Fault::Format, name, "/mask", "expected a group");
  std::vector<std::string> names = list_links(mask.get(), kMaxMaskEntries, wmask);
  for (const std::string_view required : {kTrainSplit, kValidSplit}) {
    if (std::find(names.begin(), names.end(), required) == names.end()) {
      throw_format(where("/mask/" + std::string(required)),
                   "missing (expected a list of demo names)");
    }
  }
  // train, valid first, then the others in name order (robomimic files may carry more masks).
  std::stable_partition(names.begin(), names.end(),
                        [](const std::string& s) { return s == kTrainSplit; });
  std::stable_partition(names.begin() + 1, names.end(),
                        [](const std::string& s) { return s == kValidSplit; });

  for (const std::string& split : names) {
    const std::string object = "/mask/" + split;
    const Where w = where(object);
    Hid ds(H5Dopen2(mask.get(), split.c_str(), H5P_DEFAULT));
    if (!ds) detail::throw_hdf5(Fault::Format, name, object, "expected a dataset of demo names");
    Hid type(check_id(H5Dget_type(ds.get()), Fault::Format, w, "cannot read the dtype"));
    if (H5Tget_class(type.get()) != H5T_STRING) {
      throw_format(w, "has dtype " + describe_type(type.get()) + ", expected strings (demo names)");
    }
    Hid space(check_id(H5Dget_space(ds.get()), Fault::Format, w, "cannot read the shape"));
    const std::vector<hsize_t> dims = detail::dataspace_dims(space.get(), w);
    if (dims.size() != 1) throw_format(w, "has shape " + describe_dims(dims) + ", expected (n,)");
    if (dims[0] > demos.size()) {
      throw_format(w, "lists " + std::to_string(dims[0]) + " demos, the file has " +
                          std::to_string(demos.size()));
    }
    std::vector<std::string> listed;
    if (dims[0] > 0) {
      listed = read_strings(type.get(), dims[0], kMaxNameBytes * (dims[0] + 1), w, "the demo names",
                            [&](hid_t mem, void* buffer) {
                              return H5Dread(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
                            });
    }
    std::vector<std::uint32_t> indices;
    std::vector<bool> seen(demos.size(), false);
    for (const std::string& entry : listed) {
      const std::optional<std::uint32_t> index = parse_demo_name(entry);
      std::size_t pos = demos.size();
      if (index) {
        const auto it =
            std::lower_bound(demos.begin(), demos.end(), *index,
                             [](const DemoEntry& d, std::uint32_t v) { return d.info.demo < v; });
        if (it != demos.end() && it->info.demo == *index)
          pos = static_cast<std::size_t>(it - demos.begin());
      }
      if (pos == demos.size())
        throw_format(w, "names " + in_quotes(entry) + ", which is not a demo in /data");
      if (seen[pos]) throw_format(w, "names " + in_quotes(entry) + " twice");
      seen[pos] = true;
      indices.push_back(*index);
    }
    splits.emplace_back(split, std::move(indices));
  }
  // A demo in both splits would leak validation data into training.
  std::vector<std::uint32_t> train = splits[0].second;
  std::vector<std::uint32_t> valid = splits[1].second;
  std::sort(train.begin(), train.end());
  std::sort(valid.begin(), valid.end());
  std::vector<std::uint32_t> both;
  std::set_intersection(train.begin(), train.end(), valid.begin(), valid.end(),
                        std::back_inserter(both));
  if (!both.empty()) {
    throw_format(wmask, demo_name(both.front()) + " is in both mask/train and mask/valid");
  }
}

std::size_t Reader::Impl::position(std::uint32_t demo) const {
  const auto it =
      std::lower_bound(demos.begin(), demos.end(), demo,
                       [](const DemoEntry& d, std::uint32_t v) { return d.info.demo < v; });
  if (it == demos.end() || it->info.demo != demo) {
    throw ConfigError(name + ": there is no " + demo_name(demo));
  }
  return static_cast<std::size_t>(it - demos.begin());
}

hid_t Reader::Impl::image_dataset(std::size_t pos) const {
  ++clock;
  for (auto& o : open_images) {
    if (o.pos == pos) {
      o.used = clock;
      return o.dataset.get();
    }
  }
  const DemoEntry& d = demos[pos];
  const std::string object = d.group_path + "/" + std::string(kCurrentImage);
  Hid dapl(check_id(H5Pcreate(H5P_DATASET_ACCESS), Fault::Format, where(object), "property list"));
  if (d.direct) {
    // Raw chunk reads bypass HDF5's chunk cache; don't let it hold memory for nothing.
    H5Pset_chunk_cache(dapl.get(), 0, 0, 1.0);
  }
  Hid ds(check_id(H5Dopen2(file.get(), object.c_str(), dapl.get()), Fault::Format, where(object),
                  "cannot open the images"));
  if (static_cast<int>(open_images.size()) >= options.open_datasets) {
    auto oldest =
        std::min_element(open_images.begin(), open_images.end(),
                         [](const OpenImages& a, const OpenImages& b) { return a.used < b.used; });
    open_images.erase(oldest);
  }
  open_images.push_back(OpenImages{pos, std::move(ds), clock});
  return open_images.back().dataset.get();
}

bool Reader::Impl::from_cache(const std::pair<std::size_t, std::uint64_t>& key, std::size_t offset,
                              std::size_t size, std::uint8_t* dst) const {
  if (options.cache_bytes == 0) return false;
  std::lock_guard<std::mutex> lock(cache_mutex);
  const auto it = cached.find(key);
  if (it == cached.end()) return false;
  lru.splice(lru.begin(), lru, it->second);
  std::memcpy(dst, it->second->bytes.data() + offset, size);
  return true;
}

void Reader::Impl::to_cache(const std::pair<std::size_t, std::uint64_t>& key,
                            const std::vector<std::uint8_t>& bytes) const {
  if (bytes.size() > options.cache_bytes) return;
  std::lock_guard<std::mutex> lock(cache_mutex);
  if (cached.count(key) != 0) return;  // another thread got there first
  std::vector<std::uint8_t> storage;
  while (!lru.empty() && cached_bytes + bytes.size() > options.cache_bytes) {
    // Reuse the evicted buffer: after warm-up the cache allocates nothing.
    cached_bytes -= lru.back().bytes.size();
    cached.erase(lru.back().key);
    storage = std::move(lru.back().bytes);
    lru.pop_back();
  }
  storage.assign(bytes.begin(), bytes.end());
  lru.push_front(Cached{key, std::move(storage)});
  cached.emplace(key, lru.begin());
  cached_bytes += bytes.size();
}

void Reader::Impl::load_chunk(std::size_t pos, std::uint64_t chunk, std::uint64_t sample,
                              std::vector<std::uint8_t>& out) const {
  const DemoEntry& d = demos[pos];
  const std::size_t image_bytes = image.bytes();
  const std::size_t chunk_bytes = static_cast<std::size_t>(d.chunk_images) * image_bytes;
  out.resize(chunk_bytes);
  const std::string object = d.group_path + "/" + std::string(kCurrentImage);
  const Where w = where(object);
  const std::string what = "sample " + std::to_string(sample);
  const hsize_t first = chunk * d.chunk_images;
  if (d.direct) {
    thread_local std::vector<std::uint8_t> raw;
    std::uint32_t filters = 0;
    {
      auto lock = detail::lock_hdf5();
      const hid_t ds = image_dataset(pos);
      const hsize_t offset[4] = {first, 0, 0, 0};
      hsize_t stored = 0;
      check_rc(H5Dget_chunk_storage_size(ds, offset, &stored), Fault::Format, w,
               what + ": cannot locate its chunk");
      // Deflate expands incompressible data by a few bytes per 16 KB block at most; anything
      // larger is a damaged index, refused before allocating for it.
      const std::uint64_t limit = chunk_bytes + chunk_bytes / 8 + 1024;
      if (stored == 0 || stored > limit) {
        throw_format(w, what + ": its chunk claims " + std::to_string(stored) +
                            " stored bytes for " + std::to_string(chunk_bytes) +
                            " bytes of images (damaged file)");
      }
      raw.resize(static_cast<std::size_t>(stored));
      check_rc(H5Dread_chunk(ds, H5P_DEFAULT, offset, &filters, raw.data()), Fault::Format, w,
               what + ": cannot read its chunk");
    }
    // Bit 0 of the filter mask set: HDF5 stored this chunk without deflate.
    if (d.deflated && (filters & 1u) == 0) {
      const std::string why =
          detail::inflate_exact(raw.data(), raw.size(), out.data(), chunk_bytes);
      if (!why.empty()) throw_format(w, what + ": corrupt compressed chunk (" + why + ")");
    } else {
      if (raw.size() != chunk_bytes) {
        throw_format(w, what + ": uncompressed chunk of " + std::to_string(raw.size()) +
                            " bytes, expected " + std::to_string(chunk_bytes));
      }
      std::memcpy(out.data(), raw.data(), chunk_bytes);
    }
    return;
  }
  // Any other storage: HDF5 reads (and decompresses) the slab of images this chunk covers.
  const hsize_t count_images = std::min<hsize_t>(d.chunk_images, d.info.num_samples - first);
  auto lock = detail::lock_hdf5();
  const hid_t ds = image_dataset(pos);
  Hid file_space(check_id(H5Dget_space(ds), Fault::Format, w, what + ": cannot read"));
  const hsize_t start[4] = {first, 0, 0, 0};
  const hsize_t count[4] = {count_images, hsize_t(image.height), hsize_t(image.width),
                            hsize_t(image.channels)};
  check_rc(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
           Fault::Format, w, what + ": cannot select");
  Hid mem_space(check_id(H5Screate_simple(4, count, nullptr), Fault::Format, w, what));
  check_rc(
      H5Dread(ds, H5T_NATIVE_UINT8, mem_space.get(), file_space.get(), H5P_DEFAULT, out.data()),
      Fault::Format, w, what + ": cannot read (corrupt chunk?)");
}

void Reader::Impl::read_image(std::size_t pos, std::uint64_t index, std::uint8_t* dst) const {
  const DemoEntry& d = demos[pos];
  const std::size_t image_bytes = image.bytes();
  const std::uint64_t chunk = index / d.chunk_images;
  const std::size_t within = static_cast<std::size_t>(index % d.chunk_images) * image_bytes;
  const auto key = std::make_pair(pos, chunk);
  if (from_cache(key, within, image_bytes, dst)) return;
  thread_local std::vector<std::uint8_t> buffer;
  load_chunk(pos, chunk, index, buffer);
  std::memcpy(dst, buffer.data() + within, image_bytes);
  to_cache(key, buffer);
}

// ---- Reader --------------------------------------------------------------------------------

Reader::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

std::unique_ptr<Reader::Impl> Reader::Impl::open(std::string name, ReaderOptions options,
                                                 const fs::path* path, std::string_view bytes) {
  options.validate();
  auto impl = std::make_unique<Impl>();
  impl->name = std::move(name);
  impl->options = std::move(options);
  if (path != nullptr) {
    std::error_code ec;
    const auto size = fs::file_size(*path, ec);
    if (ec) throw FileError(impl->name + ": cannot read: " + ec.message());
    std::ifstream probe(*path, std::ios::binary);
    if (!probe) throw FileError(impl->name + ": cannot open for reading");
    impl->file_bytes = size;
  } else {
    impl->file_bytes = bytes.size();
  }

  auto lock = detail::lock_hdf5();
  Hid fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), Fault::File, impl->where(), "property list"));
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  if (path != nullptr) {
    const htri_t is_hdf5 = H5Fis_hdf5(path->c_str());
    if (is_hdf5 == 0) throw FormatError(impl->name + ": not an HDF5 file");
    if (is_hdf5 < 0) detail::throw_hdf5(Fault::Format, impl->name, {}, "not an HDF5 file");
  } else {
    check_rc(H5Pset_fapl_core(fapl.get(), 1 << 16, false), Fault::File, impl->where(),
             "core driver");
    // HDF5 copies the image; it needs a non-const pointer but does not write through it.
    check_rc(H5Pset_file_image(fapl.get(), const_cast<char*>(bytes.data()), bytes.size()),
             Fault::File, impl->where(), "file image");
  }
  impl->file = Hid(
      H5Fopen(path != nullptr ? path->c_str() : impl->name.c_str(), H5F_ACC_RDONLY, fapl.get()));
  if (!impl->file) {
    detail::throw_hdf5(Fault::Format, impl->name, {},
                       "cannot open as HDF5 (truncated, damaged or not an HDF5 file)");
  }
  impl->validate_file();
  return impl;
}

Reader::Reader(const fs::path& path, ReaderOptions options)
    : impl_(Impl::open(path.string(), std::move(options), &path, {})) {}

Reader Reader::from_memory(std::string_view bytes, std::string name, ReaderOptions options) {
  return Reader(Impl::open(std::move(name), std::move(options), nullptr, bytes));
}

Reader::~Reader() = default;
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;

const std::string& Reader::name() const { return impl_->name; }
ImageFormat Reader::image_format() const { return impl_->image; }
std::uint64_t Reader::total_samples() const { return impl_->total; }
const std::vector<DemoInfo>& Reader::demos() const { return impl_->infos; }
const DemoInfo& Reader::demo(std::uint32_t demo) const {
  return impl_->infos[impl_->position(demo)];
}
const std::vector<std::string>& Reader::action_names() const { return impl_->action_names; }
const std::array<double, kActionDim>& Reader::action_min() const { return impl_->action_min; }
const std::array<double, kActionDim>& Reader::action_max() const { return impl_->action_max; }
const std::string& Reader::env_args() const { return impl_->env_args; }
std::string Reader::storage_summary() const { return impl_->storage; }

const std::vector<std::uint32_t>& Reader::split(std::string_view split) const {
  for (const auto& [name, demos] : impl_->splits) {
    if (name == split) return demos;
  }
  throw ConfigError(impl_->name + ": there is no split " + in_quotes(split) + " under /mask");
}

std::vector<std::string> Reader::split_names() const {
  std::vector<std::string> names;
  for (const auto& s : impl_->splits) names.push_back(s.first);
  return names;
}

std::span<const float> Reader::actions(std::uint32_t demo) const {
  return impl_->demos[impl_->position(demo)].actions;
}

void Reader::read_samples(std::span<const SampleRef> refs, std::span<std::uint8_t> images,
                          std::span<float> actions) const {
  const Impl& m = *impl_;
  const std::size_t image_bytes = m.image.bytes();
  if (!images.empty() && images.size() != refs.size() * image_bytes) {
    throw ConfigError("Reader.read_samples: images has " + std::to_string(images.size()) +
                      " bytes, expected " + std::to_string(refs.size() * image_bytes) + " (" +
                      std::to_string(refs.size()) + " samples x H x W x C) or 0");
  }
  if (!actions.empty() && actions.size() != refs.size() * kActionDim) {
    throw ConfigError("Reader.read_samples: actions has " + std::to_string(actions.size()) +
                      " values, expected " + std::to_string(refs.size() * kActionDim) + " or 0");
  }
  for (std::size_t k = 0; k < refs.size(); ++k) {
    const std::size_t pos = m.position(refs[k].demo);
    const DemoEntry& d = m.demos[pos];
    if (refs[k].index >= d.info.num_samples) {
      throw ConfigError(m.name + ": " + d.info.name + " has " + std::to_string(d.info.num_samples) +
                        " samples, asked for sample " + std::to_string(refs[k].index));
    }
    if (!actions.empty()) {
      std::memcpy(actions.data() + k * kActionDim, d.actions.data() + refs[k].index * kActionDim,
                  kActionDim * sizeof(float));
    }
    if (!images.empty()) m.read_image(pos, refs[k].index, images.data() + k * image_bytes);
  }
}

void Reader::read_target_image(std::uint32_t demo, std::span<std::uint8_t> out) const {
  const Impl& m = *impl_;
  const std::size_t pos = m.position(demo);
  const std::size_t bytes = m.image.bytes();
  if (out.size() != bytes) {
    throw ConfigError("Reader.read_target_image: out has " + std::to_string(out.size()) +
                      " bytes, expected " + std::to_string(bytes) + " (H x W x C)");
  }
  const auto key = std::make_pair(pos, kTargetKey);
  if (m.from_cache(key, 0, bytes, out.data())) return;
  const std::string object = m.demos[pos].group_path + "/" + std::string(kTargetImage);
  {
    auto lock = detail::lock_hdf5();
    const Where w = m.where(object);
    Hid ds(check_id(H5Dopen2(m.file.get(), object.c_str(), H5P_DEFAULT), Fault::Format, w,
                    "cannot open"));
    check_rc(H5Dread(ds.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
             Fault::Format, w, "cannot read the target image (corrupt chunk?)");
  }
  m.to_cache(key, std::vector<std::uint8_t>(out.begin(), out.end()));
}

DemoStates Reader::read_states(std::uint32_t demo) const {
  const Impl& m = *impl_;
  const DemoEntry& d = m.demos[m.position(demo)];
  const std::size_t n = static_cast<std::size_t>(d.info.num_samples);
  DemoStates s;
  auto lock = detail::lock_hdf5();
  const auto read = [&](std::string_view relative, std::size_t width, std::vector<double>& out) {
    const std::string object = d.group_path + "/" + std::string(relative);
    const Where w = m.where(object);
    out.resize(n * width);
    Hid ds(check_id(H5Dopen2(m.file.get(), object.c_str(), H5P_DEFAULT), Fault::Format, w,
                    "cannot open"));
    check_rc(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
             Fault::Format, w, "cannot read");
  };
  read(kJointPositions, kJointDim, s.joint_positions);
  read(kTcpPose, kPoseDim, s.tcp_pose);
  read(kCameraPose, kPoseDim, s.camera_pose);
  read(kBallPosition, kBallPositionDim, s.ball_position);
  read(kCommand, kCommandDim, s.command);
  read(kTime, 1, s.time);
  return s;
}

}  // namespace seegrasp::dataset
