// run_file_digest: a SHA-256 over a run file's content (docs/output.md "Content digest").
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "io/campaign_file.hpp"
#include "io/errors.hpp"
#include "io/hdf5.hpp"
#include "io/run_file.hpp"

namespace breakup::io {
namespace {

/// The canonical byte stream that is hashed: every record is a text header line and then its stored bytes,
/// preceded by their count, so that no two different contents give the same stream.
class DigestStream {
 public:
  DigestStream(std::string file) : file_(std::move(file)) {}

  void group(const std::string& path) { bytes_ += "G " + path + "\n"; }

  void dataset(hid_t parent, const std::string& name, const std::string& path) {
    H5ObjectHandle dataset(H5Dopen2(parent, name.c_str(), H5P_DEFAULT));
    if (dataset.id() < 0) fail(path, "H5Dopen");
    H5Type type(H5Dget_type(dataset.id()));
    H5Dataspace space(H5Dget_space(dataset.id()));
    if (type.id() < 0 || space.id() < 0) fail(path, "reading the type and shape");
    const std::string header = "D " + path + " " + describe(type.id(), space.id(), path);
    std::vector<char> data(element_count(space.id(), path) * H5Tget_size(type.id()));
    if (!data.empty() && H5Dread(dataset.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
      fail(path, "H5Dread");
    record(header, data);
    attributes(dataset.id(), path, false);
  }

  /// The attributes of an object in name order; on the root without the provenance ones.
  void attributes(hid_t object, const std::string& path, bool is_root) {
    std::vector<std::string> names;
    hsize_t index = 0;
    if (H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_name_a, &names) < 0)
      fail(path, "H5Aiterate");
    for (const std::string& name : names) {
      if (is_root && std::find(kDigestExcludedRootAttributes.begin(), kDigestExcludedRootAttributes.end(),
                               name) != kDigestExcludedRootAttributes.end())
        continue;
      const std::string where = path + "@" + name;
      H5Attribute attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT));
      if (attribute.id() < 0) fail(where, "H5Aopen");
      H5Type type(H5Aget_type(attribute.id()));
      H5Dataspace space(H5Aget_space(attribute.id()));
      if (type.id() < 0 || space.id() < 0) fail(where, "reading the type and shape");
      std::vector<char> data(element_count(space.id(), where) * H5Tget_size(type.id()));
      if (!data.empty() && H5Aread(attribute.id(), type.id(), data.data()) < 0) fail(where, "H5Aread");
      record("A " + where + " " + describe(type.id(), space.id(), where), data);
    }
  }

  /// A group, its attributes, then its members in name order, recursively.
  void visit(hid_t group, const std::string& path, bool is_root) {
    this->group(path);
    attributes(group, path, is_root);
    std::vector<std::string> names;
    hsize_t index = 0;
    if (H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &index, collect_name_l, &names) < 0)
      fail(path, "H5Literate");
    for (const std::string& name : names) {
      const std::string child = (path == "/" ? path : path + "/") + name;
      H5ObjectHandle member(H5Oopen(group, name.c_str(), H5P_DEFAULT));
      if (member.id() < 0) fail(child, "H5Oopen");
      const H5I_type_t kind = H5Iget_type(member.id());
      if (kind == H5I_GROUP) {
        visit(member.id(), child, false);
      } else if (kind == H5I_DATASET) {
        dataset(group, name, child);
      } else {
        throw H5Error(file_, child, "neither a group nor a dataset");
      }
    }
  }

  const std::string& bytes() const { return bytes_; }

 private:
  static herr_t collect_name_a(hid_t, const char* name, const H5A_info_t*, void* names) {
    static_cast<std::vector<std::string>*>(names)->emplace_back(name);
    return 0;
  }
  static herr_t collect_name_l(hid_t, const char* name, const H5L_info_t*, void* names) {
    static_cast<std::vector<std::string>*>(names)->emplace_back(name);
    return 0;
  }

  [[noreturn]] void fail(const std::string& object, const std::string& action) const {
    throw_library_failure(file_, object, action);
  }

  std::size_t element_count(hid_t space, const std::string& where) const {
    const hssize_t points = H5Sget_simple_extent_npoints(space);
    if (points < 0) fail(where, "H5Sget_simple_extent_npoints");
    return static_cast<std::size_t>(points);
  }

  /// "<class> <size> <sign or padding> [dims]": what a reader would see of the type and shape.
  std::string describe(hid_t type, hid_t space, const std::string& where) const {
    const H5T_class_t type_class = H5Tget_class(type);
    std::string text = std::to_string(static_cast<int>(type_class)) + " " + std::to_string(H5Tget_size(type));
    if (type_class == H5T_INTEGER) text += H5Tget_sign(type) == H5T_SGN_NONE ? " u" : " s";
    if (type_class == H5T_INTEGER || type_class == H5T_FLOAT)
      text += H5Tget_order(type) == H5T_ORDER_LE ? " le" : " be";
    if (type_class == H5T_STRING) {
      if (H5Tis_variable_str(type) != 0) throw H5Error(file_, where, "variable-length string");
      text += " pad" + std::to_string(static_cast<int>(H5Tget_strpad(type))) + " cset" +
              std::to_string(static_cast<int>(H5Tget_cset(type)));
    }
    const int rank = H5Sget_simple_extent_ndims(space);
    if (rank < 0) fail(where, "H5Sget_simple_extent_ndims");
    std::array<hsize_t, 8> dims{};
    if (rank > static_cast<int>(dims.size())) throw H5Error(file_, where, "rank above 8");
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    text += " [";
    for (int k = 0; k < rank; ++k)
      text += (k == 0 ? "" : ",") + std::to_string(dims[static_cast<std::size_t>(k)]);
    return text + "]";
  }

  void record(const std::string& header, const std::vector<char>& data) {
    bytes_ += header + " " + std::to_string(data.size()) + "\n";
    bytes_.append(data.data(), data.size());
    bytes_ += "\n";
  }

  std::string file_;
  std::string bytes_;
};

}  // namespace

std::string run_file_digest(const std::filesystem::path& path) {
  try {
    const H5File file = H5File::open_read(path);
    const H5Group root = file.root();
    DigestStream stream(path.string());
    stream.visit(root.id(), "/", true);
    return sha256_hex(stream.bytes());
  } catch (const H5Error& error) {
    throw InputError(error.file, 0, 0, error.object, error.reason);
  }
}

std::string verify_run_file_digest(const std::filesystem::path& path) {
  std::string stored;
  try {
    const H5File file = H5File::open_read(path);
    const H5Group root = file.root();
    if (!root.has_attribute(kContentDigestAttribute)) return {};
    stored = root.read_attribute<std::string>(std::string(kContentDigestAttribute));
  } catch (const H5Error& error) {
    return error.what();
  }
  std::string computed;
  try {
    computed = run_file_digest(path);
  } catch (const InputError& error) {
    return error.what();
  }
  if (computed == stored) return {};
  return path.string() + ": content digest " + computed.substr(0, 16) + "... differs from the stored " +
         std::string(kContentDigestAttribute) + " " + stored.substr(0, 16) +
         "...: a value changed after the run wrote the file";
}

}  // namespace breakup::io
