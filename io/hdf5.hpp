#pragma once
// The one seam to the HDF5 1.10 C API: owning handles, checked calls, dataset and attribute helpers.
// Every failure becomes an H5Error naming the file, the object and the library's own reason; the library's
// default error printing is switched off. Only fixed-size types are written (no variable-length strings).
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace breakup::io {

/// An HDF5 library call failed, or a file does not have the expected structure.
/// what() = "<file>:<object>: <reason>" (or "<file>: <reason>"); attributes are named "<object>@<attribute>".
struct H5Error : std::runtime_error {
  H5Error(std::string file_, std::string object_, std::string reason_)
      : std::runtime_error(file_ + (object_.empty() ? "" : ":" + object_) + ": " + reason_),
        file(std::move(file_)),
        object(std::move(object_)),
        reason(std::move(reason_)) {}

  std::string file;    ///< the file as the caller named it
  std::string object;  ///< path inside the file, empty for file-level errors
  std::string reason;  ///< what failed, with the library's own reasons
};

/// Throws the H5Error of a failed library call: "<action> failed: <the library's reason>", on one line (on a
/// full disk the reason is the system's, e.g. "No space left on device"). Clears this thread's error stack.
[[noreturn]] void throw_library_failure(std::string file, std::string object, std::string_view action);

/// Datasets of at least this many bytes are chunked and compressed; smaller ones are stored contiguous.
inline constexpr std::size_t kH5CompressMinBytes = 16 * 1024;
/// [bytes] target size of one chunk, well inside HDF5's default 1 MiB chunk cache.
inline constexpr std::size_t kH5ChunkTargetBytes = 256 * 1024;
/// zlib level of the deflate filter (behind the byte-shuffle filter) on chunked datasets.
inline constexpr unsigned kH5DeflateLevel = 4;

/// Owns one HDF5 identifier and releases it with the matching close function.
template <herr_t (*Close)(hid_t)>
class H5Handle {
 public:
  H5Handle() = default;
  explicit H5Handle(hid_t id) : id_(id) {}
  H5Handle(H5Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  H5Handle& operator=(H5Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  ~H5Handle() { reset(); }

  hid_t id() const { return id_; }
  /// Gives up ownership without closing.
  hid_t release() { return std::exchange(id_, H5I_INVALID_HID); }

 private:
  void reset() {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
};

using H5Dataspace = H5Handle<H5Sclose>;
using H5Type = H5Handle<H5Tclose>;
using H5PropertyList = H5Handle<H5Pclose>;
using H5Attribute = H5Handle<H5Aclose>;
using H5ObjectHandle = H5Handle<H5Oclose>;  ///< a group or a dataset
using H5FileHandle = H5Handle<H5Fclose>;

/// Shape of a 1-D `[rows]` or 2-D `[rows, columns]` dataset.
struct H5Extent {
  std::size_t rows = 0;
  std::size_t columns = 0;  ///< 0 for a 1-D dataset
  std::size_t size() const { return columns == 0 ? rows : rows * columns; }
  bool operator==(const H5Extent&) const = default;
};

/// A group or dataset, with the file and object path that error messages name. Carries the attribute helpers.
class H5Object {
 public:
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  hid_t id() const { return handle_.id(); }

  /// Sets a scalar attribute, replacing an existing one of that name. Strings are fixed-length UTF-8,
  /// null-terminated, of size length + 1.
  void write_attribute(std::string_view name, std::string_view value) const;
  void write_attribute(std::string_view name, double value) const;
  void write_attribute(std::string_view name, std::int32_t value) const;
  void write_attribute(std::string_view name, std::int64_t value) const;
  void write_attribute(std::string_view name, std::uint64_t value) const;
  /// Sets a 1-D float64 array attribute of values.size() elements (at least 1).
  void write_attribute(std::string_view name, std::span<const double> values) const;

  /// Reads a scalar attribute; T is double, std::int32_t, std::int64_t, std::uint64_t or std::string.
  /// Throws if it is missing or of another type class.
  template <class T>
  T read_attribute(std::string_view name) const;

  /// Reads a float64 attribute of any number of elements (a scalar gives one). Throws if it is missing or
  /// of another type class.
  std::vector<double> read_attribute_doubles(std::string_view name) const;

  bool has_attribute(std::string_view name) const;
  /// Attribute names in creation order.
  std::vector<std::string> attribute_names() const;

 protected:
  H5Object(H5ObjectHandle handle, std::string file, std::string path)
      : handle_(std::move(handle)), file_(std::move(file)), path_(std::move(path)) {}
  /// Path of a child, or of this object when `child` is empty.
  std::string object_path(std::string_view child = {}) const;

 private:
  void write_scalar_attribute(std::string_view name, hid_t file_type, hid_t memory_type,
                              const void* value) const;
  void write_attribute_in(std::string_view name, hid_t space, hid_t file_type, hid_t memory_type,
                          const void* value) const;
  H5ObjectHandle handle_;
  std::string file_;
  std::string path_;
};

/// A dataset of numbers or fixed-length strings.
class H5Dataset : public H5Object {
 public:
  H5Extent extent() const;
  std::vector<double> read_doubles() const;
  std::vector<std::int64_t> read_int64() const;
  std::vector<std::int32_t> read_int32() const;
  std::vector<std::string> read_strings() const;  ///< 1-D only; each string ends at its first null byte
  /// Reads rows first .. first + count - 1 of a 1-D or 2-D floating-point dataset (a hyperslab) into `out`,
  /// which must hold count * max(1, columns) values; throws when the rows are out of range.
  void read_rows(std::size_t first, std::size_t count, std::span<double> out) const;

 private:
  friend class H5Group;
  using H5Object::H5Object;
  void read_numbers(H5T_class_t expected_class, hid_t memory_type, void* out) const;
};

/// A group; the root group of a file is H5File::root().
class H5Group : public H5Object {
 public:
  /// Creates a child group that tracks the creation order of its links and attributes. `name` must be one
  /// link name: non-empty, without '/', not ".".
  H5Group create_group(std::string_view name) const;
  H5Group open_group(std::string_view name) const;
  H5Dataset open_dataset(std::string_view name) const;
  bool contains(std::string_view name) const;
  void remove(std::string_view name) const;
  /// Names of the links in this group, in creation order where tracked, else in name order.
  std::vector<std::string> child_names() const;

  /// Writes a dataset of `extent.size()` values; contiguous when small, else chunked with shuffle + deflate.
  H5Dataset write_dataset(std::string_view name, std::span<const double> values, H5Extent extent) const;
  H5Dataset write_dataset(std::string_view name, std::span<const std::int64_t> values, H5Extent extent) const;
  H5Dataset write_dataset(std::string_view name, std::span<const std::int32_t> values, H5Extent extent) const;
  /// Writes a 1-D dataset of fixed-length UTF-8 strings of size longest + 1 (at least 1).
  H5Dataset write_strings(std::string_view name, const std::vector<std::string>& values) const;

 private:
  friend class H5File;
  using H5Object::H5Object;
  H5Dataset write_numbers(std::string_view name, hid_t file_type, hid_t memory_type, std::size_t value_count,
                          const void* values, H5Extent extent) const;
  H5Dataset create_dataset(std::string_view name, hid_t file_type, H5Extent extent) const;
};

/// An open HDF5 file. Objects opened from it must be destroyed before it is closed.
class H5File {
 public:
  /// Creates (truncating) a file that tracks link and attribute creation order.
  static H5File create(const std::filesystem::path& path);
  /// Opens an existing file; throws naming the file when it is missing, truncated or not HDF5.
  static H5File open_read(const std::filesystem::path& path);
  static H5File open_read_write(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  H5Group root() const;
  /// Flushes and closes, reporting failure, e.g. objects still open (the destructor closes silently).
  void close();

 private:
  H5File(H5FileHandle handle, std::filesystem::path path)
      : handle_(std::move(handle)), path_(std::move(path)) {}
  static H5File open(const std::filesystem::path& path, unsigned flags);
  H5FileHandle handle_;
  std::filesystem::path path_;
};

}  // namespace breakup::io
