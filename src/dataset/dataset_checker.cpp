#include "dataset_checker.hpp"

#include <sstream>

namespace seegrasp::dataset::detail {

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

Hid DatasetChecker::open(hid_t group, const std::string& group_path, std::string_view relative,
                         Kind kind, const ShapeRule& rule, std::vector<hsize_t>& dims,
                         Storage* storage) const {
  const std::string object = group_path + "/" + std::string(relative);
  const Where where{file_, object};
  const std::string expected = std::string(kind_name(kind)) + " " + rule.text;
  if (!link_exists(group, relative, where))
    throw_format(where, "missing (expected " + expected + ")");
  Hid ds(H5Dopen2(group, std::string(relative).c_str(), H5P_DEFAULT));
  if (!ds) throw_hdf5(Fault::Format, file_, object, "expected a dataset " + expected);
  add_object(ds.get(), where);
  Hid type(check_id(H5Dget_type(ds.get()), Fault::Format, where, "cannot read the dtype"));
  if (!type_is(type.get(), kind)) {
    throw_format(where, "has dtype " + describe_type(type.get()) + ", expected " + kind_name(kind));
  }
  Hid space(check_id(H5Dget_space(ds.get()), Fault::Format, where, "cannot read the shape"));
  dims = dataspace_dims(space.get(), where);
  bool match = dims.size() == rule.dims.size();
  for (std::size_t i = 0; match && i < dims.size(); ++i) {
    match = rule.dims[i] < 0 || dims[i] == static_cast<hsize_t>(rule.dims[i]);
  }
  if (!match) throw_format(where, "has shape " + describe_dims(dims) + ", expected " + rule.text);
  if (storage == nullptr) check_storage(ds.get(), dims, where);
  return ds;
}

Storage DatasetChecker::check_storage(hid_t ds, const std::vector<hsize_t>& dims,
                                      const Where& where) const {
  Hid type(check_id(H5Dget_type(ds), Fault::Format, where, "cannot read the dtype"));
  Storage s = check_storage(ds, dims, H5Tget_size(type.get()), where);
  if (!s.fletcher32 && !dims.empty() && element_count(dims, where) > 0) {
    // "/data/demo_3/obs/current_image" -> "obs/current_image": one entry for all demos.
    std::string_view object = where.object;
    const std::string_view prefix = "/data/demo_";
    if (object.substr(0, prefix.size()) == prefix) {
      const std::size_t slash = object.find('/', prefix.size());
      if (slash != std::string_view::npos) object.remove_prefix(slash + 1);
    }
    without_checksum_.emplace(object);
  }
  return s;
}

Storage DatasetChecker::check_storage(hid_t ds, const std::vector<hsize_t>& dims,
                                      std::size_t element_size, const Where& where) const {
  Storage s;
  Hid dcpl(check_id(H5Dget_create_plist(ds), Fault::Format, where, "cannot read the layout"));
  s.layout = H5Pget_layout(dcpl.get());
  std::uint64_t bytes = 0;
  if (mul_overflows(element_count(dims, where), element_size, bytes)) {
    throw_format(where, "claims more than 2^64 bytes");
  }
  switch (s.layout) {
    case H5D_CONTIGUOUS:
      check_contiguous(ds, dcpl.get(), dims, bytes, where);
      break;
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
    case H5D_CHUNKED:
      check_chunked(ds, dcpl.get(), dims, element_size, where, s);
      break;
    case H5D_VIRTUAL:
      // A view onto other datasets, in this file or others: where a source is missing libhdf5
      // reads the fill value without a word, so a label would read 0.25 and an image black.
      throw_format(where, "is a virtual dataset (a view onto other datasets, read as fill values "
                          "where a source is missing): refused (a dataset must hold its own "
                          "data)");
    default:
      throw_format(where, "has an unknown storage layout");
  }
  return s;
}

void DatasetChecker::check_contiguous(hid_t ds, hid_t dcpl, const std::vector<hsize_t>& dims,
                                      std::uint64_t bytes, const Where& where) const {
  // Raw data in files beside this one (H5Pset_external): not data of this file, and read as
  // zeros where those files are missing.
  const int external = H5Pget_external_count(dcpl);
  if (external != 0) {
    throw_format(where, "keeps its data in " + std::to_string(external) +
                            " external raw file(s), not in this file: refused (a dataset "
                            "must hold its own data)");
  }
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
}

void DatasetChecker::check_chunked(hid_t ds, hid_t dcpl, const std::vector<hsize_t>& dims,
                                   std::size_t element_size, const Where& where, Storage& s) const {
  const int rank = H5Pget_chunk(dcpl, 0, nullptr);
  if (rank != static_cast<int>(dims.size())) {
    throw_format(
        where, "has chunks of rank " + std::to_string(rank) + " for shape " + describe_dims(dims));
  }
  s.chunk.resize(dims.size());
  check_rc(H5Pget_chunk(dcpl, rank, s.chunk.data()), Fault::Format, where,
           "cannot read the chunk shape");
  check_chunks_fit(ds, dims, s.chunk, where);
  const std::uint64_t chunks = count_chunks(dims, s.chunk, element_size, where);
  hsize_t written = 0;
  // HDF5 1.10 needs the dataset's own dataspace here (H5S_ALL is refused).
  Hid space(check_id(H5Dget_space(ds), Fault::Format, where, "cannot read the shape"));
  check_rc(H5Dget_num_chunks(ds, space.get(), &written), Fault::Format, where,
           "cannot count the chunks");
  if (written != chunks) {
    throw_format(where, "has " + std::to_string(written) + " of its " + std::to_string(chunks) +
                            " chunks written (incomplete file)");
  }
  read_filters(dcpl, where, s);
}

void DatasetChecker::check_chunks_fit(hid_t ds, const std::vector<hsize_t>& dims,
                                      const std::vector<hsize_t>& chunk, const Where& where) const {
  // Chunks may outgrow an extendible axis, never a fixed one: libhdf5 1.10 trusts that and
  // copies out of bounds otherwise (a fuzzed file with a (32, 8224, 3) chunk for a (32, 32, 3)
  // image made it crash).
  std::vector<hsize_t> max_dims(dims.size());
  {
    Hid space(check_id(H5Dget_space(ds), Fault::Format, where, "cannot read the shape"));
    check_rc(H5Sget_simple_extent_dims(space.get(), nullptr, max_dims.data()), Fault::Format, where,
             "cannot read the shape");
  }
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (max_dims[i] != H5S_UNLIMITED && (max_dims[i] < dims[i] || chunk[i] > max_dims[i])) {
      throw_format(where, "has chunks " + describe_dims(chunk) + " larger than its fixed shape " +
                              describe_dims(max_dims));
    }
  }
}

std::uint64_t DatasetChecker::count_chunks(const std::vector<hsize_t>& dims,
                                           const std::vector<hsize_t>& chunk,
                                           std::size_t element_size, const Where& where) const {
  std::uint64_t chunk_bytes = element_size;
  std::uint64_t chunks = 1;
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (chunk[i] == 0) throw_format(where, "has a chunk dimension of 0");
    if (mul_overflows(chunk_bytes, chunk[i], chunk_bytes) ||
        chunk_bytes > options_.max_chunk_bytes) {
      throw_format(where, "has chunks " + describe_dims(chunk) + " of more than " +
                              std::to_string(options_.max_chunk_bytes) + " bytes");
    }
    const std::uint64_t along = dims[i] / chunk[i] + (dims[i] % chunk[i] != 0);
    if (mul_overflows(chunks, along, chunks)) throw_format(where, "claims too many chunks");
  }
  return chunks;
}

void DatasetChecker::read_filters(hid_t dcpl, const Where& where, Storage& s) const {
  s.filters = H5Pget_nfilters(dcpl);
  check_rc(s.filters, Fault::Format, where, "cannot read the filters");
  std::vector<H5Z_filter_t> ids;
  for (int i = 0; i < s.filters; ++i) {
    unsigned flags = 0;
    unsigned config = 0;
    std::size_t cd_count = 8;
    unsigned cd[8] = {};
    char filter_name[64] = {};
    const H5Z_filter_t id = H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &cd_count, cd,
                                           sizeof filter_name, filter_name, &config);
    if (id < 0) throw_hdf5(Fault::Format, file_, where.object, "cannot read a filter");
    if (H5Zfilter_avail(id) <= 0) {
      throw_format(where, "is compressed with filter " + std::to_string(id) + " (" + filter_name +
                              "), which this HDF5 build does not have");
    }
    ids.push_back(id);
    if (id == H5Z_FILTER_DEFLATE) s.deflate_level = cd_count > 0 ? cd[0] : 0;
    s.filter_names.emplace_back(id == H5Z_FILTER_DEFLATE      ? "deflate"
                                : id == H5Z_FILTER_SHUFFLE    ? "shuffle"
                                : id == H5Z_FILTER_FLETCHER32 ? "fletcher32"
                                                              : filter_name);
  }
  s.fletcher32 = !ids.empty() && ids.back() == H5Z_FILTER_FLETCHER32;
  const std::size_t before_checksum = ids.size() - (s.fletcher32 ? 1 : 0);
  s.deflate = before_checksum == 1 && ids.front() == H5Z_FILTER_DEFLATE;
  s.own_filters = before_checksum == 0 || s.deflate;
}

std::string describe_storage(const Storage& s, bool direct) {
  std::ostringstream out;
  if (s.layout == H5D_CHUNKED) {
    out << "chunks " << describe_dims(s.chunk);
    if (s.filters == 0) out << ", uncompressed";
    for (std::size_t i = 0; i < s.filter_names.size(); ++i) {
      out << (i ? " + " : ", ") << s.filter_names[i];
      if (s.filter_names[i] == "deflate") out << " level " << s.deflate_level;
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

}  // namespace seegrasp::dataset::detail
