#pragma once
// Internal: HDF5 attributes as the dataset file uses them, read by the reader and written by the
// writer (one place for both sides of the format). Every function needs the HDF5 lock held
// (hdf5.hpp). Readers throw FormatError naming the file, the object and the attribute; writers
// throw FileError.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hdf5.hpp"

namespace seegrasp::dataset::detail {

// ---- reading --------------------------------------------------------------------------------

// Opens attribute `name` of `object`; FormatError if it is missing.
Hid open_attribute(hid_t object, const char* name, const Where& where);
// Element count of an attribute, requiring a scalar or a 1-D array.
std::uint64_t attribute_count(hid_t attr, const char* name, const Where& where);
// The attribute's type class; its description ("float64", ...) into `description` if given.
H5T_class_t attribute_class(hid_t attr, const Where& where, std::string* description);

// One integer.
std::int64_t read_int_attribute(hid_t object, const char* name, const Where& where);
// Exactly `count` finite numbers (integers are read as doubles).
std::vector<double> read_float_attribute(hid_t object, const char* name, std::size_t count,
                                         const Where& where);
// Fixed-length strings, at most `max_bytes` in all.
std::vector<std::string> read_string_attribute(hid_t object, const char* name,
                                               std::size_t max_bytes, const Where& where);
// Exactly one fixed-length string.
std::string read_one_string_attribute(hid_t object, const char* name, std::size_t max_bytes,
                                      const Where& where);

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

// ---- writing --------------------------------------------------------------------------------

// Creates attribute `name` of `file_type` with shape `dims` ({} = scalar) and writes `data`.
void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data, const Where& where);
void write_attribute_i64(hid_t object, const char* name, std::int64_t value, const Where& where);
void write_attribute_f64(hid_t object, const char* name, const std::vector<double>& values,
                         bool scalar, const Where& where);
// Fixed-length, NUL-padded UTF-8 strings (what read_string_attribute accepts; see there).
void write_attribute_strings(hid_t object, const char* name, const std::vector<std::string>& values,
                             bool scalar, const Where& where);

}  // namespace seegrasp::dataset::detail
