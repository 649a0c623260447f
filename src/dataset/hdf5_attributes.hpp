#pragma once
// Internal: HDF5 attributes as the dataset file uses them, read by the reader and written by the
// writer (one place for both sides of the format). Every function needs the HDF5 lock held
// (hdf5.hpp). Readers throw FormatError naming the file, the object and the attribute; writers
// throw FileError.
#include <cstdint>
#include <functional>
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
// Strings (fixed- or variable-length), at most `max_bytes` in all.
std::vector<std::string> read_string_attribute(hid_t object, const char* name,
                                               std::size_t max_bytes, const Where& where);
// Exactly one string.
std::string read_one_string_attribute(hid_t object, const char* name, std::size_t max_bytes,
                                      const Where& where);

// Strings from a string-typed attribute or dataset of `count` elements on dataspace `space`,
// bounded by `max_bytes` in all. `read(mem_type, buffer)` performs the H5Aread/H5Dread.
// Fixed-length strings (what the writer stores, as robomimic does for its masks) and
// variable-length ones (what h5py writes for a Python str) alike. A variable-length string's
// bytes live in HDF5's global heap, whose parser in libhdf5 1.10 crashes and hangs on corrupt
// files: the Reader opens an untrusted file in a checker process first (ReaderOptions::isolate),
// which is what makes reading them safe.
std::vector<std::string> read_strings_impl(hid_t file_type, hid_t space, std::uint64_t count,
                                           std::size_t max_bytes, const Where& where,
                                           std::string_view what,
                                           const std::function<herr_t(hid_t, void*)>& read);

template <typename ReadFn>
std::vector<std::string> read_strings(hid_t file_type, hid_t space, std::uint64_t count,
                                      std::size_t max_bytes, const Where& where,
                                      std::string_view what, ReadFn read) {
  return read_strings_impl(file_type, space, count, max_bytes, where, what, read);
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
