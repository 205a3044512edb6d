#pragma once
/// \file One small RAII layer over the HDF5 C API (after DOLFINx io/HDF5Interface, plus the
/// RAII handles it lacks). Free of global state: every call checks its return and throws
/// InputError naming the file and object on failure. Dense arrays are written in C
/// (row-major) order, the order h5py and numpy read, and carry `shape` and `order`
/// attributes; sparse matrices are CSC groups (`data`, `indices`, `indptr`, `shape`).

#include "io/eigen_types.h"

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace shimmy::io::h5 {

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept { swap(other); }
  Handle& operator=(Handle&& other) noexcept {
    Handle tmp(std::move(other));
    swap(tmp);
    return *this;
  }
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = -1;
  }
  /// Gives up ownership without closing; returns the identifier.
  [[nodiscard]] hid_t release() {
    const hid_t id = id_;
    id_ = -1;
    return id;
  }
  [[nodiscard]] hid_t id() const { return id_; }
  [[nodiscard]] bool valid() const { return id_ >= 0; }

 private:
  void swap(Handle& other) noexcept {
    std::swap(id_, other.id_);
    std::swap(closer_, other.closer_);
  }
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

/// A group (or the root group) of an open file; `where()` names it in messages.
class Group {
 public:
  Group(Handle handle, std::string file, std::string path)
      : handle_(std::move(handle)), file_(std::move(file)), path_(std::move(path)) {}

  [[nodiscard]] hid_t id() const { return handle_.id(); }
  /// "file.h5:/group" for error messages.
  [[nodiscard]] std::string where(std::string_view child = {}) const;
  [[nodiscard]] const std::string& file_name() const { return file_; }

  [[nodiscard]] Group create_group(const std::string& name);
  [[nodiscard]] Group open_group(const std::string& name) const;
  /// True when a link (group or dataset) of that name exists in this group.
  [[nodiscard]] bool contains(const std::string& name) const;
  /// Names of the links in this group, in creation (or name) order.
  [[nodiscard]] std::vector<std::string> children() const;

  // Attributes on this group.
  void set_attribute(const std::string& name, std::string_view value);
  void set_attribute(const std::string& name, double value);
  void set_attribute(const std::string& name, std::int64_t value);
  void set_attribute(const std::string& name, const std::vector<std::string>& values);
  void set_attribute(const std::string& name, std::span<const double> values);
  void set_attribute(const std::string& name, std::span<const std::int64_t> values);
  [[nodiscard]] bool has_attribute(const std::string& name) const;
  [[nodiscard]] std::string string_attribute(const std::string& name) const;
  [[nodiscard]] std::vector<std::string> strings_attribute(const std::string& name) const;
  [[nodiscard]] double double_attribute(const std::string& name) const;
  [[nodiscard]] std::vector<double> doubles_attribute(const std::string& name) const;
  [[nodiscard]] std::int64_t int_attribute(const std::string& name) const;

  /// Writes a C-order array of `dims` (product = data.size()); `shape_doc` names the axes,
  /// e.g. "(n_nodes, 3)", and is stored as the `shape` attribute with `order` = "C".
  void write(const std::string& name, std::span<const double> data, const std::vector<std::uint64_t>& dims,
             std::string_view shape_doc, std::string_view description = {});
  void write(const std::string& name, std::span<const std::int64_t> data, const std::vector<std::uint64_t>& dims,
             std::string_view shape_doc, std::string_view description = {});
  void write(const std::string& name, std::span<const std::int32_t> data, const std::vector<std::uint64_t>& dims,
             std::string_view shape_doc, std::string_view description = {});
  void write(const std::string& name, std::span<const std::uint8_t> data, const std::vector<std::uint64_t>& dims,
             std::string_view shape_doc, std::string_view description = {});
  void write_strings(const std::string& name, const std::vector<std::string>& values,
                     std::string_view description = {});

  /// Reads a whole dataset converted to double / int64; `dims` receives its shape.
  [[nodiscard]] std::vector<double> read_doubles(const std::string& name,
                                                 std::vector<std::uint64_t>* dims = nullptr) const;
  [[nodiscard]] std::vector<std::int64_t> read_ints(const std::string& name,
                                                    std::vector<std::uint64_t>* dims = nullptr) const;
  [[nodiscard]] std::vector<std::string> read_strings(const std::string& name) const;

  /// Dense matrix as a C-order (rows, cols) dataset.
  void write_matrix(const std::string& name, const Eigen::Ref<const Matrix>& a, std::string_view shape_doc,
                    std::string_view description = {});
  /// Reads a (rows, cols) dataset; a negative expected size accepts any, otherwise a
  /// mismatch throws InputError naming the dataset and both shapes.
  [[nodiscard]] Matrix read_matrix(const std::string& name, Index expected_rows = -1, Index expected_cols = -1) const;
  void write_vector(const std::string& name, const Eigen::Ref<const Vector>& v, std::string_view shape_doc,
                    std::string_view description = {});
  [[nodiscard]] Vector read_vector(const std::string& name, Index expected_size = -1) const;

  /// Sparse matrix as a CSC group: data (nnz), indices (nnz, row of each entry),
  /// indptr (n_cols + 1), shape (2), attribute format = "csc" (scipy.sparse.csc_matrix).
  void write_csc(const std::string& name, const SparseMatrix& a, std::string_view description = {});
  [[nodiscard]] SparseMatrix read_csc(const std::string& name) const;

 private:
  [[nodiscard]] Handle open_dataset(const std::string& name) const;
  Handle handle_;
  std::string file_;
  std::string path_;
};

/// An HDF5 file opened for writing (truncating) or reading.
class File {
 public:
  /// Creates (truncates) a file for writing.
  [[nodiscard]] static File create(const std::filesystem::path& path);
  /// Opens an existing file read-only. A missing, truncated or non-HDF5 file is an
  /// InputError naming it.
  [[nodiscard]] static File open(const std::filesystem::path& path);

  [[nodiscard]] Group root() const;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// Flushes and closes; errors on close (disk full) are reported, not swallowed.
  void close();

 private:
  File(Handle handle, std::filesystem::path path) : handle_(std::move(handle)), path_(std::move(path)) {}
  Handle handle_;
  std::filesystem::path path_;
};

/// Writes `path` atomically: `fill` writes the root group of a temporary HDF5 file, which is
/// closed and renamed onto `path` only when `fill` returns (io/atomic_output.h). On an
/// exception nothing is left behind and an existing `path` is untouched.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(Group& root)>& fill);
/// The same, written straight to `path` (a temporary path of an io::OutputSet).
void write_file(const std::filesystem::path& path, const std::function<void(Group& root)>& fill);

}  // namespace shimmy::io::h5
