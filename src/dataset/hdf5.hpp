#pragma once
// Internal: the HDF5 C API made safe to use from C++. Not installed; never include it from a
// public header (no HDF5 type leaves the dataset module).
//
// Debian's libhdf5 is built without thread safety: any two HDF5 calls at once, from any threads,
// may corrupt its global state. Every HDF5 call in this module is made while holding
// lock_hdf5()'s lock, including the destruction of Hid handles.
#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace seegrasp::dataset::detail {

// The process-wide HDF5 lock. The first call initialises the library and turns off HDF5's
// automatic error printing: errors reach the user as exceptions (throw_hdf5) instead.
std::unique_lock<std::mutex> lock_hdf5();

// An owned HDF5 identifier of any kind (file, group, dataset, dataspace, type, property list,
// attribute), released with H5Idec_ref. Destroy only while holding the HDF5 lock.
class Hid {
 public:
  Hid() = default;
  explicit Hid(hid_t id) : id_(id) {}
  ~Hid() { reset(); }
  Hid(Hid&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Hid& operator=(Hid&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;

  hid_t get() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }
  void reset();
  // Closes a file and reports whether HDF5 managed to flush it (a full disk shows up here).
  herr_t close_file();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Which exception an HDF5 failure becomes: FileError (I/O: create, write, flush) or FormatError
// (the file's contents cannot be read as expected).
enum class Fault { File, Format };

// Takes HDF5's error stack as text (the most specific messages, innermost last; empty if none)
// and clears it.
std::string take_hdf5_errors();

// Throws FileError or FormatError "<file>: <object>: <what>: <HDF5's explanation>", clearing
// HDF5's error stack. `object` may be empty.
[[noreturn]] void throw_hdf5(Fault fault, std::string_view file, std::string_view object,
                             std::string_view what);

// Where a call is made, for messages.
struct Where {
  std::string_view file;
  std::string_view object;
};

// Throws FormatError "<file>: <object>: <what>" (a check of ours failed, not an HDF5 call).
[[noreturn]] void throw_format(const Where& where, std::string_view what);

inline hid_t check_id(hid_t id, Fault fault, const Where& where, std::string_view what) {
  if (id < 0) throw_hdf5(fault, where.file, where.object, what);
  return id;
}
inline herr_t check_rc(herr_t rc, Fault fault, const Where& where, std::string_view what) {
  if (rc < 0) throw_hdf5(fault, where.file, where.object, what);
  return rc;
}

// "uint8", "int64", "float32", "float64", "string", "compound", ... for messages.
std::string describe_type(hid_t type);
// "(10, 32, 32, 3)", "()" for a scalar.
std::string describe_dims(const std::vector<hsize_t>& dims);

// The dimensions of a dataspace; throws FormatError for a null dataspace.
std::vector<hsize_t> dataspace_dims(hid_t space, const Where& where);

// a * b into `out`; true (and `out` unspecified) if it overflows. For sizes computed from a
// file's claims.
bool mul_overflows(std::uint64_t a, std::uint64_t b, std::uint64_t& out);
// The number of elements of `dims`; throws FormatError if it overflows 64 bits.
std::uint64_t element_count(const std::vector<hsize_t>& dims, const Where& where);

// A simple dataspace of `dims` (a FileError if HDF5 refuses it: the writer's call).
Hid simple_space(const std::vector<hsize_t>& dims, const Where& where);

// The names of a group's links in name order; throws FormatError if there are more than
// `max_links` (a file cannot make us list millions of names).
std::vector<std::string> list_links(hid_t group, std::uint64_t max_links, const Where& where);
// Whether the path `relative` (a/b/c) exists below `group`, tested one component at a time.
// Every component that exists must be a hard link (require_hard_link).
bool link_exists(hid_t group, std::string_view relative, const Where& where);
// Throws FormatError naming the link unless `name` (one component) below `loc` is a hard link:
// a soft link, an external link (into another file) or a user-defined link would make data
// appear under a name that does not hold it.
void require_hard_link(hid_t loc, const std::string& name, const Where& where);

// The objects (groups, datasets) a reader has met, by their address in the file: an object
// reached under a second name, or one with more than one hard link, is refused, so that every
// demonstration, dataset and mask holds data of its own.
class ObjectRegistry {
 public:
  void add(hid_t object, const Where& where);

 private:
  std::vector<std::pair<haddr_t, std::string>> seen_;  // address, object path
};

}  // namespace seegrasp::dataset::detail
