#include "io/hdf5.h"

#include "io/atomic_output.h"
#include "io/check.h"
#include "io/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <numeric>

namespace shimmy::io::h5 {
namespace {

/// Silences HDF5's own error-stack printing once: we report errors ourselves.
void silence_hdf5_errors() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

Handle checked(hid_t id, Handle::Closer closer, const std::string& what) {
  if (id < 0) throw InputError(what);
  return Handle(id, closer);
}

void check(herr_t status, const std::string& what) {
  if (status < 0) throw InputError(what);
}

/// The write side: a failure to create or write an object (a full disk, no permission) is
/// an OutputError, not bad input.
Handle created(hid_t id, Handle::Closer closer, const std::string& what) {
  if (id < 0) throw OutputError(what);
  return Handle(id, closer);
}

void written(herr_t status, const std::string& what) {
  if (status < 0) throw OutputError(what);
}

Handle simple_space(const std::vector<std::uint64_t>& dims) {
  std::vector<hsize_t> hdims(dims.begin(), dims.end());
  if (hdims.empty()) return checked(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate failed");
  return checked(H5Screate_simple(static_cast<int>(hdims.size()), hdims.data(), nullptr), H5Sclose,
                 "H5Screate_simple failed");
}

/// Creation property lists without the objects' modification and change times: two runs
/// with the same inputs write byte-identical files (provenance hashes downstream stay put).
Handle untimed(hid_t plist_class) {
  Handle p = checked(H5Pcreate(plist_class), H5Pclose, "cannot create an HDF5 property list");
  check(H5Pset_obj_track_times(p.id(), 0), "cannot switch off HDF5 object times");
  return p;
}

/// Fixed-length UTF-8 strings of `size` bytes, zero-padded (numpy's 'S'). shimmy writes no
/// variable-length strings: their text lives in HDF5's global heap, which has no checksum,
/// and a damaged heap entry makes HDF5's reader copy past its buffers. Fixed-length text
/// sits in checksummed object headers (attributes, small datasets) or checksummed chunks.
Handle fixed_string_type(std::size_t size) {
  Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy failed");
  check(H5Tset_size(type.id(), std::max<std::size_t>(size, 1)), "H5Tset_size failed");
  check(H5Tset_strpad(type.id(), H5T_STR_NULLPAD), "H5Tset_strpad failed");
  check(H5Tset_cset(type.id(), H5T_CSET_UTF8), "H5Tset_cset failed");
  return type;
}

/// The values packed into one buffer of `size` bytes each, zero-padded.
std::vector<char> packed_strings(const std::vector<std::string>& values, std::size_t size) {
  std::vector<char> buffer(values.size() * size, '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::copy(values[i].begin(), values[i].end(), buffer.begin() + i * size);
  return buffer;
}

std::size_t longest(const std::vector<std::string>& values) {
  std::size_t n = 1;
  for (const auto& v : values) n = std::max(n, v.size());
  return n;
}

std::uint64_t product(const std::vector<std::uint64_t>& dims) {
  return std::accumulate(dims.begin(), dims.end(), std::uint64_t{1}, std::multiplies<>());
}

/// Reads fixed-length strings from an attribute or dataset (variable-length ones are refused).
template <typename ReadFn>
std::vector<std::string> read_string_array(hid_t file_type, hid_t space, ReadFn&& read, const std::string& where) {
  const hssize_t n_points = H5Sget_simple_extent_npoints(space);
  if (n_points < 0) throw input_error("{}: cannot read its dataspace", where);
  const auto n = static_cast<std::size_t>(n_points);
  std::vector<std::string> out;
  out.reserve(n);
  if (n == 0) return out;
  if (H5Tget_class(file_type) != H5T_STRING) throw input_error("{}: expected a string, found another type", where);
  if (H5Tis_variable_str(file_type) > 0) {
    // Not read at all: the text is in the global heap, which no checksum covers, and a
    // damaged heap entry makes HDF5's own reader overrun its buffers.
    throw input_error(
        "{}: a variable-length string; shimmy files hold fixed-length strings only (written by "
        "another program, or edited with h5py: write it with numpy.bytes_)",
        where);
  }
  // Null-padded in memory: every byte of a string as long as the type is kept.
  const std::size_t size = H5Tget_size(file_type);
  Handle mem = checked(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy failed");
  check(H5Tset_size(mem.id(), size), "H5Tset_size failed");
  check(H5Tset_strpad(mem.id(), H5T_STR_NULLPAD), "H5Tset_strpad failed");
  const H5T_cset_t cset = H5Tget_cset(file_type);  // HDF5 converts no text between ASCII and UTF-8
  if (cset != H5T_CSET_ERROR) check(H5Tset_cset(mem.id(), cset), "H5Tset_cset failed");
  std::vector<char> raw(n * size);
  check(read(mem.id(), raw.data()), where + ": cannot read strings");
  for (std::size_t i = 0; i < n; ++i) {
    const char* s = raw.data() + i * size;
    std::size_t len = 0;
    while (len < size && s[len] != '\0') ++len;
    out.emplace_back(s, len);
  }
  return out;
}

template <typename T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    return H5T_NATIVE_UINT8;
  } else if constexpr (std::is_same_v<T, double>) {
    return H5T_NATIVE_DOUBLE;
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return H5T_NATIVE_INT64;
  } else {
    static_assert(std::is_same_v<T, std::int32_t>);
    return H5T_NATIVE_INT32;
  }
}

/// Data up to this size sits in the dataset's object header (compact layout), which the
/// file format's metadata checksum covers; larger data is chunked with its own checksum.
constexpr std::uint64_t k_compact_bytes = 8 * 1024;
/// About 1 MiB per chunk: few chunk records, and one chunk fits HDF5's default chunk cache.
constexpr std::uint64_t k_chunk_bytes = 1024 * 1024;

/// The creation property list of a dataset of `dims` with elements of `element_bytes`:
/// - rank 0, empty or small: compact (the object header's checksum covers the values);
/// - otherwise chunked along the first dimension, with HDF5's Fletcher-32 checksum filter,
///   so that damaged data is an error on read, not a silently different number;
/// - integer data (CSC indices, connectivity, DOF maps) is also shuffled and deflated: it
///   shrinks to 2-15 % at about 400 MB/s. Floating-point data is not: measured on the nose
///   gear's matrices, deflate left 80-90 % of a stiffness matrix at 40 MB/s.
Handle dataset_creation(const std::vector<std::uint64_t>& dims, std::uint64_t element_bytes, bool compress) {
  Handle dcpl = untimed(H5P_DATASET_CREATE);
  const std::uint64_t n = product(dims);
  if (dims.empty() || n == 0 || n * element_bytes <= k_compact_bytes) {
    check(H5Pset_layout(dcpl.id(), H5D_COMPACT), "cannot set HDF5 compact layout");
    return dcpl;
  }
  std::vector<hsize_t> chunk(dims.begin(), dims.end());
  const std::uint64_t row_bytes = n / dims[0] * element_bytes;
  // Equal chunks: HDF5 stores a partial last chunk (and checksums it) at the full size.
  const std::uint64_t rows_per_chunk =
      std::clamp<std::uint64_t>(k_chunk_bytes / std::max<std::uint64_t>(row_bytes, 1), 1, dims[0]);
  const std::uint64_t n_chunks = (dims[0] + rows_per_chunk - 1) / rows_per_chunk;
  chunk[0] = (dims[0] + n_chunks - 1) / n_chunks;
  check(H5Pset_chunk(dcpl.id(), static_cast<int>(chunk.size()), chunk.data()), "cannot set HDF5 chunks");
  if (compress && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    check(H5Pset_shuffle(dcpl.id()), "cannot set the HDF5 shuffle filter");
    check(H5Pset_deflate(dcpl.id(), 1), "cannot set the HDF5 deflate filter");
  }
  // Last, so that the checksum is of the stored bytes and is verified before inflating.
  check(H5Pset_fletcher32(dcpl.id()), "cannot set the HDF5 Fletcher-32 filter");
  return dcpl;
}

template <typename T>
void write_array(Group& group, const std::string& name, std::span<const T> data, const std::vector<std::uint64_t>& dims,
                 std::string_view shape_doc, std::string_view description) {
  if (product(dims) != data.size()) {
    SHIMMY_FAIL("{}: {} values do not fill the shape", group.where(name), data.size());
  }
  Handle space = simple_space(dims);
  Handle dcpl = dataset_creation(dims, sizeof(T), std::is_integral_v<T>);
  Handle dset =
      created(H5Dcreate2(group.id(), name.c_str(), native_type<T>(), space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
              H5Dclose, group.where(name) + ": cannot create dataset");
  if (!data.empty()) {
    written(H5Dwrite(dset.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
            group.where(name) + ": cannot write dataset");
  }
  Group as_object(std::move(dset), group.file_name(), group.where(name));
  // Attributes on a dataset use the same code path as on a group.
  as_object.set_attribute("shape", shape_doc);
  as_object.set_attribute("order", std::string_view("C"));
  if (!description.empty()) as_object.set_attribute("description", description);
}

/// Checks that `dset` holds numbers readable as T; returns its element count (and shape).
template <typename T>
std::uint64_t array_size(hid_t dset, const std::string& where, std::vector<std::uint64_t>* dims_out) {
  Handle space = checked(H5Dget_space(dset), H5Sclose, where + ": cannot read its dataspace");
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 0) throw input_error("{}: cannot read its rank", where);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  Handle type = checked(H5Dget_type(dset), H5Tclose, where + ": cannot read its type");
  const H5T_class_t cls = H5Tget_class(type.id());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw input_error("{}: expected a numeric dataset", where);
  if (std::is_integral_v<T> && cls == H5T_FLOAT)
    throw input_error("{}: expected integers, found floating point", where);
  std::uint64_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (dims_out != nullptr) dims_out->assign(dims.begin(), dims.end());
  return n;
}

/// Reads the whole of `dset` (array_size elements) into `out`, converting to T.
template <typename T>
void read_array_into(hid_t dset, const std::string& where, T* out, std::uint64_t n) {
  if (n > 0) {
    check(H5Dread(dset, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out),
          where + ": cannot read dataset (damaged or truncated file: a checksum or read failed)");
  }
}

template <typename T>
std::vector<T> read_array(hid_t dset, const std::string& where, std::vector<std::uint64_t>* dims_out) {
  std::vector<T> out(array_size<T>(dset, where, dims_out));
  read_array_into(dset, where, out.data(), out.size());
  return out;
}

Handle open_attribute(hid_t object, const std::string& name, const std::string& where) {
  if (H5Aexists(object, name.c_str()) <= 0) throw input_error("{}: attribute '{}' is missing", where, name);
  return checked(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose,
                 fmt::format("{}: cannot open attribute '{}'", where, name));
}

void replace_attribute(hid_t object, const std::string& name) {
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
}

/// shimmy writes the HDF5 1.10 format (superblock version 3), whose metadata HDF5 verifies
/// by checksum before parsing it. Files in the original format (superblock 0 or 1) carry
/// no checksums, and HDF5 1.10's parser of that metadata can be crashed by damaged bytes:
/// they are refused before HDF5 opens them.
void check_superblock_version(const std::filesystem::path& path) {
  static constexpr unsigned char k_signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::ifstream in(path, std::ios::binary);
  // The superblock sits at 0, 512, 1024, 2048, ... (after a user block).
  for (std::uint64_t offset = 0; in; offset = offset == 0 ? 512 : 2 * offset) {
    in.seekg(static_cast<std::streamoff>(offset));
    unsigned char head[9] = {};
    if (!in.read(reinterpret_cast<char*>(head), sizeof head)) break;
    if (!std::equal(std::begin(k_signature), std::end(k_signature), head)) continue;
    if (head[8] < 2) {
      throw input_error(
          "{}: an HDF5 file in the format before 1.8 (superblock version {}), which carries no "
          "checksums: not written by this shimmy; rerun the stage that writes it",
          path.string(), static_cast<int>(head[8]));
    }
    return;
  }
  throw input_error("{}: no HDF5 superblock found (foreign or truncated?)", path.string());
}

}  // namespace

std::string Group::where(std::string_view child) const {
  std::string path = path_;
  if (!child.empty()) {
    if (path.empty() || path.back() != '/') path += '/';
    path += child;
  }
  if (path.find(':') != std::string::npos) return path;  // already qualified (dataset views)
  return file_ + ":" + path;
}

Group Group::create_group(const std::string& name) {
  Handle gcpl = untimed(H5P_GROUP_CREATE);
  Handle g = created(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.id(), H5P_DEFAULT), H5Gclose,
                     where(name) + ": cannot create group");
  return Group(std::move(g), file_, where(name).substr(file_.size() + 1));
}

Group Group::open_group(const std::string& name) const {
  if (!contains(name)) throw input_error("{}: group is missing", where(name));
  Handle g = checked(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), H5Gclose, where(name) + ": is not a group");
  return Group(std::move(g), file_, where(name).substr(file_.size() + 1));
}

bool Group::contains(const std::string& name) const {
  // H5Lexists only checks the last component; shimmy names are single components.
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> Group::children() const {
  H5G_info_t info;
  check(H5Gget_info(id(), &info), where() + ": cannot list group");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) throw input_error("{}: cannot read link name", where());
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT);
    names.push_back(std::move(name));
  }
  return names;
}

void Group::set_attribute(const std::string& name, std::string_view value) {
  replace_attribute(id(), name);
  Handle type = fixed_string_type(value.size());
  Handle space = checked(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate failed");
  Handle attr = created(H5Acreate2(id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                        where() + ": cannot create attribute " + name);
  const std::vector<char> buffer = packed_strings({std::string(value)}, std::max<std::size_t>(value.size(), 1));
  written(H5Awrite(attr.id(), type.id(), buffer.data()), where() + ": cannot write attribute " + name);
}

void Group::set_attribute(const std::string& name, double value) {
  replace_attribute(id(), name);
  Handle space = checked(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate failed");
  Handle attr = created(H5Acreate2(id(), name.c_str(), H5T_NATIVE_DOUBLE, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                        H5Aclose, where() + ": cannot create attribute " + name);
  written(H5Awrite(attr.id(), H5T_NATIVE_DOUBLE, &value), where() + ": cannot write attribute " + name);
}

void Group::set_attribute(const std::string& name, std::int64_t value) {
  replace_attribute(id(), name);
  Handle space = checked(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate failed");
  Handle attr = created(H5Acreate2(id(), name.c_str(), H5T_NATIVE_INT64, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                        H5Aclose, where() + ": cannot create attribute " + name);
  written(H5Awrite(attr.id(), H5T_NATIVE_INT64, &value), where() + ": cannot write attribute " + name);
}

void Group::set_attribute(const std::string& name, const std::vector<std::string>& values) {
  replace_attribute(id(), name);
  const std::size_t size = longest(values);
  Handle type = fixed_string_type(size);
  Handle space = simple_space({values.size()});
  Handle attr = created(H5Acreate2(id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                        where() + ": cannot create attribute " + name);
  const std::vector<char> buffer = packed_strings(values, size);
  if (!values.empty())
    written(H5Awrite(attr.id(), type.id(), buffer.data()), where() + ": cannot write attribute " + name);
}

void Group::set_attribute(const std::string& name, std::span<const double> values) {
  replace_attribute(id(), name);
  Handle space = simple_space({values.size()});
  Handle attr = created(H5Acreate2(id(), name.c_str(), H5T_NATIVE_DOUBLE, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                        H5Aclose, where() + ": cannot create attribute " + name);
  if (!values.empty()) {
    written(H5Awrite(attr.id(), H5T_NATIVE_DOUBLE, values.data()), where() + ": cannot write attribute " + name);
  }
}

void Group::set_attribute(const std::string& name, std::span<const std::int64_t> values) {
  replace_attribute(id(), name);
  Handle space = simple_space({values.size()});
  Handle attr = created(H5Acreate2(id(), name.c_str(), H5T_NATIVE_INT64, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                        H5Aclose, where() + ": cannot create attribute " + name);
  if (!values.empty()) {
    written(H5Awrite(attr.id(), H5T_NATIVE_INT64, values.data()), where() + ": cannot write attribute " + name);
  }
}

bool Group::has_attribute(const std::string& name) const { return H5Aexists(id(), name.c_str()) > 0; }

std::string Group::string_attribute(const std::string& name) const {
  auto values = strings_attribute(name);
  if (values.size() != 1) throw input_error("{}: attribute '{}' is not a single string", where(), name);
  return values.front();
}

std::vector<std::string> Group::strings_attribute(const std::string& name) const {
  Handle attr = open_attribute(id(), name, where());
  Handle type = checked(H5Aget_type(attr.id()), H5Tclose, "H5Aget_type failed");
  Handle space = checked(H5Aget_space(attr.id()), H5Sclose, "H5Aget_space failed");
  return read_string_array(
      type.id(), space.id(), [&](hid_t mem, void* buf) { return H5Aread(attr.id(), mem, buf); },
      where() + " attribute '" + name + "'");
}

double Group::double_attribute(const std::string& name) const {
  auto values = doubles_attribute(name);
  if (values.size() != 1) throw input_error("{}: attribute '{}' is not a single number", where(), name);
  return values.front();
}

std::vector<double> Group::doubles_attribute(const std::string& name) const {
  Handle attr = open_attribute(id(), name, where());
  Handle type = checked(H5Aget_type(attr.id()), H5Tclose, "H5Aget_type failed");
  const H5T_class_t cls = H5Tget_class(type.id());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) throw input_error("{}: attribute '{}' is not numeric", where(), name);
  Handle space = checked(H5Aget_space(attr.id()), H5Sclose, "H5Aget_space failed");
  const hssize_t n = H5Sget_simple_extent_npoints(space.id());
  std::vector<double> out(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (!out.empty())
    check(H5Aread(attr.id(), H5T_NATIVE_DOUBLE, out.data()), where() + ": cannot read attribute " + name);
  return out;
}

std::int64_t Group::int_attribute(const std::string& name) const {
  Handle attr = open_attribute(id(), name, where());
  Handle type = checked(H5Aget_type(attr.id()), H5Tclose, "H5Aget_type failed");
  if (H5Tget_class(type.id()) != H5T_INTEGER) throw input_error("{}: attribute '{}' is not an integer", where(), name);
  Handle space = checked(H5Aget_space(attr.id()), H5Sclose, "H5Aget_space failed");
  if (H5Sget_simple_extent_npoints(space.id()) != 1) {
    throw input_error("{}: attribute '{}' is not a single integer", where(), name);
  }
  std::int64_t value = 0;
  check(H5Aread(attr.id(), H5T_NATIVE_INT64, &value), where() + ": cannot read attribute " + name);
  return value;
}

void Group::write(const std::string& name, std::span<const double> data, const std::vector<std::uint64_t>& dims,
                  std::string_view shape_doc, std::string_view description) {
  write_array<double>(*this, name, data, dims, shape_doc, description);
}
void Group::write(const std::string& name, std::span<const std::int64_t> data, const std::vector<std::uint64_t>& dims,
                  std::string_view shape_doc, std::string_view description) {
  write_array<std::int64_t>(*this, name, data, dims, shape_doc, description);
}
void Group::write(const std::string& name, std::span<const std::int32_t> data, const std::vector<std::uint64_t>& dims,
                  std::string_view shape_doc, std::string_view description) {
  write_array<std::int32_t>(*this, name, data, dims, shape_doc, description);
}

void Group::write(const std::string& name, std::span<const std::uint8_t> data, const std::vector<std::uint64_t>& dims,
                  std::string_view shape_doc, std::string_view description) {
  write_array<std::uint8_t>(*this, name, data, dims, shape_doc, description);
}

void Group::write_strings(const std::string& name, const std::vector<std::string>& values,
                          std::string_view description) {
  const std::size_t size = longest(values);
  Handle type = fixed_string_type(size);
  Handle space = simple_space({values.size()});
  Handle dcpl = dataset_creation({values.size()}, size, true);
  Handle dset = created(H5Dcreate2(id(), name.c_str(), type.id(), space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                        H5Dclose, where(name) + ": cannot create dataset");
  const std::vector<char> buffer = packed_strings(values, size);
  if (!values.empty()) {
    written(H5Dwrite(dset.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
            where(name) + ": cannot write");
  }
  if (!description.empty()) {
    Group as_object(std::move(dset), file_, where(name));
    as_object.set_attribute("description", description);
  }
}

Handle Group::open_dataset(const std::string& name) const {
  if (!contains(name)) throw input_error("{}: dataset is missing", where(name));
  return checked(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), H5Dclose, where(name) + ": is not a dataset");
}

std::vector<double> Group::read_doubles(const std::string& name, std::vector<std::uint64_t>* dims) const {
  Handle dset = open_dataset(name);
  return read_array<double>(dset.id(), where(name), dims);
}

std::vector<std::int64_t> Group::read_ints(const std::string& name, std::vector<std::uint64_t>* dims) const {
  Handle dset = open_dataset(name);
  return read_array<std::int64_t>(dset.id(), where(name), dims);
}

std::vector<std::string> Group::read_strings(const std::string& name) const {
  Handle dset = open_dataset(name);
  Handle type = checked(H5Dget_type(dset.id()), H5Tclose, "H5Dget_type failed");
  Handle space = checked(H5Dget_space(dset.id()), H5Sclose, "H5Dget_space failed");
  return read_string_array(
      type.id(), space.id(),
      [&](hid_t mem, void* buf) { return H5Dread(dset.id(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); }, where(name));
}

void Group::write_matrix(const std::string& name, const Eigen::Ref<const Matrix>& a, std::string_view shape_doc,
                         std::string_view description) {
  // C order: transpose the column-major storage.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = a;
  write(name, std::span<const double>(row_major.data(), static_cast<std::size_t>(row_major.size())),
        {static_cast<std::uint64_t>(a.rows()), static_cast<std::uint64_t>(a.cols())}, shape_doc, description);
}

Matrix Group::read_matrix(const std::string& name, Index expected_rows, Index expected_cols) const {
  std::vector<std::uint64_t> dims;
  const auto data = read_doubles(name, &dims);
  if (dims.size() != 2) throw input_error("{}: expected a 2-D dataset, found rank {}", where(name), dims.size());
  const auto rows = static_cast<Index>(dims[0]);
  const auto cols = static_cast<Index>(dims[1]);
  if ((expected_rows >= 0 && rows != expected_rows) || (expected_cols >= 0 && cols != expected_cols)) {
    throw input_error("{}: expected shape ({}, {}), found ({}, {})", where(name),
                      expected_rows >= 0 ? std::to_string(expected_rows) : "any",
                      expected_cols >= 0 ? std::to_string(expected_cols) : "any", rows, cols);
  }
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(data.data(), rows,
                                                                                                  cols);
}

void Group::write_vector(const std::string& name, const Eigen::Ref<const Vector>& v, std::string_view shape_doc,
                         std::string_view description) {
  write(name, std::span<const double>(v.data(), static_cast<std::size_t>(v.size())),
        {static_cast<std::uint64_t>(v.size())}, shape_doc, description);
}

Vector Group::read_vector(const std::string& name, Index expected_size) const {
  std::vector<std::uint64_t> dims;
  const auto data = read_doubles(name, &dims);
  if (dims.size() != 1) throw input_error("{}: expected a 1-D dataset, found rank {}", where(name), dims.size());
  if (expected_size >= 0 && static_cast<Index>(dims[0]) != expected_size) {
    throw input_error("{}: expected {} values, found {}", where(name), expected_size, dims[0]);
  }
  return Eigen::Map<const Vector>(data.data(), static_cast<Index>(data.size()));
}

void Group::write_csc(const std::string& name, const SparseMatrix& a, std::string_view description) {
  SparseMatrix compressed = a;
  compressed.makeCompressed();
  Group g = create_group(name);
  g.set_attribute("format", std::string_view("csc"));
  if (!description.empty()) g.set_attribute("description", description);
  const auto nnz = static_cast<std::size_t>(compressed.nonZeros());
  const auto n_cols = static_cast<std::size_t>(compressed.cols());
  g.write("data", std::span<const double>(compressed.valuePtr(), nnz), {nnz}, "(nnz,)");
  // Indices are stored as 64-bit integers whatever the in-memory index type.
  const std::vector<std::int64_t> indices(compressed.innerIndexPtr(), compressed.innerIndexPtr() + nnz);
  const std::vector<std::int64_t> indptr(compressed.outerIndexPtr(), compressed.outerIndexPtr() + n_cols + 1);
  g.write("indices", std::span<const std::int64_t>(indices), {nnz}, "(nnz,)", "row index of each stored value");
  g.write("indptr", std::span<const std::int64_t>(indptr), {n_cols + 1}, "(n_cols + 1,)",
          "column j holds data[indptr[j]:indptr[j+1]]");
  const std::int64_t shape[2] = {compressed.rows(), compressed.cols()};
  g.write("shape", std::span<const std::int64_t>(shape, 2), {2}, "(2,)", "(n_rows, n_cols)");
}

SparseMatrix Group::read_csc(const std::string& name) const {
  Group g = open_group(name);
  if (g.has_attribute("format") && g.string_attribute("format") != "csc") {
    throw input_error("{}: expected a CSC sparse matrix, found format '{}'", g.where(), g.string_attribute("format"));
  }
  const auto shape = g.read_ints("shape");
  if (shape.size() != 2 || shape[0] < 0 || shape[1] < 0) throw input_error("{}: bad 'shape'", g.where());
  // Straight into the matrix's own arrays (indices converted to 32 bits by HDF5): a
  // 300k-DOF K is 250 MB, and every extra copy is memory touched for the first time.
  const Handle data = g.open_dataset("data");
  const Handle indices = g.open_dataset("indices");
  const Handle indptr = g.open_dataset("indptr");
  const std::uint64_t nnz = array_size<double>(data.id(), g.where("data"), nullptr);
  const std::uint64_t n_indices = array_size<std::int32_t>(indices.id(), g.where("indices"), nullptr);
  const std::uint64_t n_indptr = array_size<std::int32_t>(indptr.id(), g.where("indptr"), nullptr);
  const auto n_cols = shape[1];
  if (nnz > static_cast<std::uint64_t>(std::numeric_limits<SparseMatrix::StorageIndex>::max()) ||
      shape[0] > std::numeric_limits<SparseMatrix::StorageIndex>::max() ||
      shape[1] > std::numeric_limits<SparseMatrix::StorageIndex>::max()) {
    throw input_error("{}: sparse matrix too large for 32-bit indices", g.where());
  }
  if (n_indptr != static_cast<std::uint64_t>(n_cols + 1) || n_indices != nnz) {
    throw input_error("{}: inconsistent CSC arrays (indptr {}, indices {}, data {}, shape {}x{})", g.where(), n_indptr,
                      n_indices, nnz, shape[0], shape[1]);
  }
  SparseMatrix a(shape[0], shape[1]);
  a.resizeNonZeros(static_cast<Index>(nnz));
  read_array_into(data.id(), g.where("data"), a.valuePtr(), nnz);
  read_array_into(indices.id(), g.where("indices"), a.innerIndexPtr(), nnz);
  read_array_into(indptr.id(), g.where("indptr"), a.outerIndexPtr(), n_indptr);
  const auto* p = a.outerIndexPtr();
  if (p[0] != 0 || static_cast<std::uint64_t>(p[n_cols]) != nnz) {
    throw input_error("{}: inconsistent CSC arrays (indptr runs from {} to {}, data {})", g.where(), p[0], p[n_cols],
                      nnz);
  }
  for (Index j = 0; j < n_cols; ++j) {
    if (p[j + 1] < p[j]) throw input_error("{}: indptr is not non-decreasing", g.where());
  }
  const auto* r = a.innerIndexPtr();
  for (std::uint64_t k = 0; k < nnz; ++k) {
    if (r[k] < 0 || r[k] >= shape[0])
      throw input_error("{}: row index {} outside 0..{}", g.where(), r[k], shape[0] - 1);
  }
  // Sparse algorithms assume each column's rows ascend, once each.
  for (Index j = 0; j < n_cols; ++j) {
    for (auto k = p[j] + 1; k < p[j + 1]; ++k) {
      if (r[k] <= r[k - 1]) {
        throw input_error("{}: column {} lists row {} after row {}: expected ascending rows, each once", g.where(), j,
                          r[k], r[k - 1]);
      }
    }
  }
  const double* v = a.valuePtr();
  for (std::uint64_t k = 0; k < nnz; ++k) {
    if (!std::isfinite(v[k]))
      throw input_error("{}: value {} of 'data' is {}: expected finite numbers", g.where(), k, v[k]);
  }
  return a;
}

File File::create(const std::filesystem::path& path) {
  silence_hdf5_errors();
  Handle fcpl = untimed(H5P_FILE_CREATE);  // the root group's times
  // The HDF5 1.10 file format: its metadata (superblock, object headers, indices) carries
  // checksums, and chunked datasets get compact chunk indices. Fixed, not "latest", so that
  // a newer library writes the same bytes.
  Handle fapl = checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create an HDF5 property list");
  check(H5Pset_libver_bounds(fapl.id(), H5F_LIBVER_V110, H5F_LIBVER_V110), "cannot set the HDF5 file format");
  Handle f = created(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.id(), fapl.id()), H5Fclose,
                     fmt::format("{}: cannot create HDF5 file", path.string()));
  return File(std::move(f), path);
}

File File::open(const std::filesystem::path& path) {
  silence_hdf5_errors();
  // (A named pipe had hung here, in HDF5's open, waiting for a writer; a directory had been
  // "not an HDF5 file (foreign or truncated)".)
  if (const std::string why = not_an_input_file(path); !why.empty())
    throw input_error("{}: {} (expected a shimmy HDF5 file)", path.string(), why);
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    throw input_error("{}: not an HDF5 file (foreign or truncated; expected a shimmy HDF5 output)", path.string());
  }
  check_superblock_version(path);
  note_input(path);
  Handle f = checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
                     fmt::format("{}: cannot open HDF5 file (truncated or damaged?)", path.string()));
  return File(std::move(f), path);
}

Group File::root() const {
  Handle g = checked(H5Gopen2(handle_.id(), "/", H5P_DEFAULT), H5Gclose,
                     fmt::format("{}: cannot open root group (truncated or damaged?)", path_.string()));
  return Group(std::move(g), path_.string(), "/");
}

void File::close() {
  if (!handle_.valid()) return;
  written(H5Fflush(handle_.id(), H5F_SCOPE_GLOBAL), path_.string() + ": cannot flush HDF5 file (disk full?)");
  written(H5Fclose(handle_.release()), path_.string() + ": cannot close HDF5 file (disk full?)");
}

void write_file(const std::filesystem::path& path, const std::function<void(Group& root)>& fill) {
  File file = File::create(path);
  {
    Group root = file.root();
    fill(root);
  }
  file.close();
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(Group& root)>& fill) {
  AtomicOutput output(path);
  write_file(output.temp_path(), fill);
  output.commit();
}

}  // namespace shimmy::io::h5
