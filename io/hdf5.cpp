#include "io/hdf5.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <type_traits>

namespace breakup::io {
namespace {

constexpr unsigned kTrackAndIndexOrder = H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED;

herr_t collect_error_description(unsigned, const H5E_error2_t* error, void* client) {
  auto& reasons = *static_cast<std::vector<std::string>*>(client);
  if (error->desc != nullptr && error->desc[0] != '\0') reasons.emplace_back(error->desc);
  return 0;
}

/// The library's error stack of this thread as one line, then cleared. When the file driver names the
/// system's reason (its description carries "error message = '...'", e.g. 'No space left on device' on a
/// full disk), that reason alone: the rest of the stack repeats it a dozen times and the driver's own text
/// holds a time stamp with a line break. Otherwise every distinct description, most specific first.
std::string library_reason() {
  std::vector<std::string> reasons;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error_description, &reasons);
  H5Eclear2(H5E_DEFAULT);
  constexpr std::string_view kSystemMessage = "error message = '";
  for (const auto& reason : reasons) {
    const std::size_t start = reason.find(kSystemMessage);
    if (start == std::string::npos) continue;
    const std::size_t from = start + kSystemMessage.size();
    const std::size_t end = reason.find('\'', from);
    if (end != std::string::npos && end > from) return reason.substr(from, end - from);
  }
  std::string text;
  std::string previous;
  for (auto reason : reasons) {
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    if (reason == previous) continue;
    text += (text.empty() ? "" : "; ") + reason;
    previous = reason;
  }
  return text.empty() ? "no reason given by the HDF5 library" : text;
}

/// The file and object that a failure names.
struct Where {
  std::string file;
  std::string object;
};

[[noreturn]] void fail(const Where& where, std::string_view action) {
  throw_library_failure(where.file, where.object, action);
}

[[noreturn]] void reject(const Where& where, std::string reason) {
  throw H5Error(where.file, where.object, std::move(reason));
}

hid_t check_id(hid_t id, const Where& where, std::string_view action) {
  if (id < 0) fail(where, action);
  return id;
}

void check(herr_t status, const Where& where, std::string_view action) {
  if (status < 0) fail(where, action);
}

/// HDF5 closes what is still open from an atexit handler; after a failed write (a full disk, a file-size
/// limit) an object the library could not close is left half-closed, and that handler crashed (SIGSEGV after
/// a clean error message). Every object here is closed by its RAII handle, so the handler is not needed: it
/// is switched off before the library is first used (a static initializer of this file, the only HDF5
/// caller).
const bool kNoAtExit = [] {
  H5dont_atexit();
  return true;
}();

/// The error stack and its printing are per thread in a thread-safe HDF5 build: switch printing off on each
/// entry.
void silence_error_printing() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

std::string child_path(const std::string& parent, std::string_view name) {
  return (parent == "/" ? parent : parent + "/") + std::string(name);
}

H5PropertyList create_plist(hid_t plist_class, const Where& where) {
  return H5PropertyList(check_id(H5Pcreate(plist_class), where, "H5Pcreate"));
}

/// Object creation properties shared by groups and datasets: no time stamps (identical content gives
/// identical bytes), attributes kept in creation order.
void set_object_creation(hid_t plist, const Where& where) {
  check(H5Pset_obj_track_times(plist, 0), where, "H5Pset_obj_track_times");
  check(H5Pset_attr_creation_order(plist, kTrackAndIndexOrder), where, "H5Pset_attr_creation_order");
}

H5Type fixed_string_type(std::size_t size, const Where& where) {
  H5Type type(check_id(H5Tcopy(H5T_C_S1), where, "H5Tcopy"));
  check(H5Tset_size(type.id(), std::max<std::size_t>(size, 1)), where, "H5Tset_size");
  check(H5Tset_strpad(type.id(), H5T_STR_NULLTERM), where, "H5Tset_strpad");
  check(H5Tset_cset(type.id(), H5T_CSET_UTF8), where, "H5Tset_cset");
  return type;
}

H5Dataspace simple_space(H5Extent extent, const Where& where) {
  const std::array<hsize_t, 2> dims{extent.rows, extent.columns};
  return H5Dataspace(check_id(H5Screate_simple(extent.columns == 0 ? 1 : 2, dims.data(), nullptr), where,
                              "H5Screate_simple"));
}

bool is_link_name(std::string_view name) {
  return !name.empty() && name != "." && name.find('/') == std::string_view::npos;
}

void require_link_name(std::string_view name, const Where& where) {
  if (!is_link_name(name))
    reject(where, "invalid name \"" + std::string(name) + "\" (must be non-empty, without '/', not \".\")");
}

herr_t collect_link_name(hid_t, const char* name, const H5L_info_t*, void* client) {
  static_cast<std::vector<std::string>*>(client)->emplace_back(name);
  return 0;
}

herr_t collect_attribute_name(hid_t, const char* name, const H5A_info_t*, void* client) {
  static_cast<std::vector<std::string>*>(client)->emplace_back(name);
  return 0;
}

template <class T>
struct NativeType;
template <>
struct NativeType<double> {
  static hid_t id() { return H5T_NATIVE_DOUBLE; }
  static constexpr H5T_class_t type_class = H5T_FLOAT;
};
template <>
struct NativeType<std::int32_t> {
  static hid_t id() { return H5T_NATIVE_INT32; }
  static constexpr H5T_class_t type_class = H5T_INTEGER;
};
template <>
struct NativeType<std::int64_t> {
  static hid_t id() { return H5T_NATIVE_INT64; }
  static constexpr H5T_class_t type_class = H5T_INTEGER;
};
template <>
struct NativeType<std::uint64_t> {
  static hid_t id() { return H5T_NATIVE_UINT64; }
  static constexpr H5T_class_t type_class = H5T_INTEGER;
};

}  // namespace

void throw_library_failure(std::string file, std::string object, std::string_view action) {
  throw H5Error(std::move(file), std::move(object), std::string(action) + " failed: " + library_reason());
}

// ---- H5Object: attributes
// ------------------------------------------------------------------------------------------

std::string H5Object::object_path(std::string_view child) const {
  return child.empty() ? path_ : child_path(path_, child);
}

bool H5Object::has_attribute(std::string_view name) const {
  const std::string key(name);
  const htri_t exists = H5Aexists(id(), key.c_str());
  if (exists < 0) fail(Where{file(), path() + "@" + key}, "H5Aexists");
  return exists > 0;
}

void H5Object::write_attribute_in(std::string_view name, hid_t space, hid_t file_type, hid_t memory_type,
                                  const void* value) const {
  const std::string key(name);
  const Where here{file(), path() + "@" + key};
  require_link_name(name, here);
  if (has_attribute(name)) check(H5Adelete(id(), key.c_str()), here, "H5Adelete");
  H5Attribute attribute(
      check_id(H5Acreate2(id(), key.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), here, "H5Acreate"));
  check(H5Awrite(attribute.id(), memory_type, value), here, "H5Awrite");
}

void H5Object::write_scalar_attribute(std::string_view name, hid_t file_type, hid_t memory_type,
                                      const void* value) const {
  const Where here{file(), path() + "@" + std::string(name)};
  H5Dataspace space(check_id(H5Screate(H5S_SCALAR), here, "H5Screate"));
  write_attribute_in(name, space.id(), file_type, memory_type, value);
}

void H5Object::write_attribute(std::string_view name, std::span<const double> values) const {
  const Where here{file(), path() + "@" + std::string(name)};
  if (values.empty()) reject(here, "an array attribute needs at least one value");
  const hsize_t size = values.size();
  H5Dataspace space(check_id(H5Screate_simple(1, &size, nullptr), here, "H5Screate_simple"));
  write_attribute_in(name, space.id(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data());
}

namespace {

/// An open attribute with its type and shape, and where it is for error messages.
struct OpenAttribute {
  Where here;
  H5Attribute attribute;
  H5Type type;
  H5Dataspace space;
};

OpenAttribute open_attribute(const H5Object& object, std::string_view name) {
  const std::string key(name);
  OpenAttribute open{Where{object.file(), object.path() + "@" + key}, {}, {}, {}};
  if (!object.has_attribute(name)) reject(open.here, "missing attribute");
  open.attribute =
      H5Attribute(check_id(H5Aopen(object.id(), key.c_str(), H5P_DEFAULT), open.here, "H5Aopen"));
  open.type = H5Type(check_id(H5Aget_type(open.attribute.id()), open.here, "H5Aget_type"));
  open.space = H5Dataspace(check_id(H5Aget_space(open.attribute.id()), open.here, "H5Aget_space"));
  return open;
}

}  // namespace

std::vector<double> H5Object::read_attribute_doubles(std::string_view name) const {
  const OpenAttribute open = open_attribute(*this, name);
  if (H5Tget_class(open.type.id()) != H5T_FLOAT) reject(open.here, "attribute of another type class");
  const hssize_t points = H5Sget_simple_extent_npoints(open.space.id());
  if (points < 0) fail(open.here, "H5Sget_simple_extent_npoints");
  std::vector<double> values(static_cast<std::size_t>(points));
  if (!values.empty())
    check(H5Aread(open.attribute.id(), H5T_NATIVE_DOUBLE, values.data()), open.here, "H5Aread");
  return values;
}

void H5Object::write_attribute(std::string_view name, std::string_view value) const {
  const std::string text(value);
  const H5Type type = fixed_string_type(text.size() + 1, Where{file(), path() + "@" + std::string(name)});
  write_scalar_attribute(name, type.id(), type.id(), text.c_str());
}
void H5Object::write_attribute(std::string_view name, double value) const {
  write_scalar_attribute(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}
void H5Object::write_attribute(std::string_view name, std::int32_t value) const {
  write_scalar_attribute(name, H5T_STD_I32LE, H5T_NATIVE_INT32, &value);
}
void H5Object::write_attribute(std::string_view name, std::int64_t value) const {
  write_scalar_attribute(name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}
void H5Object::write_attribute(std::string_view name, std::uint64_t value) const {
  write_scalar_attribute(name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value);
}

template <class T>
T H5Object::read_attribute(std::string_view name) const {
  const OpenAttribute open = open_attribute(*this, name);
  const Where& here = open.here;
  const H5Attribute& attribute = open.attribute;
  const H5Type& type = open.type;
  const H5Dataspace& space = open.space;
  if (H5Sget_simple_extent_npoints(space.id()) != 1) reject(here, "attribute is not a scalar");
  const H5T_class_t type_class = H5Tget_class(type.id());
  if constexpr (std::is_same_v<T, std::string>) {
    if (type_class != H5T_STRING || H5Tis_variable_str(type.id()) != 0)
      reject(here, "attribute is not a fixed-length string");
    std::string text(H5Tget_size(type.id()), '\0');
    check(H5Aread(attribute.id(), type.id(), text.data()), here, "H5Aread");
    text.resize(std::strlen(text.c_str()));
    return text;
  } else {
    if (type_class != NativeType<T>::type_class) reject(here, "attribute of another type class");
    T value{};
    check(H5Aread(attribute.id(), NativeType<T>::id(), &value), here, "H5Aread");
    return value;
  }
}
template double H5Object::read_attribute<double>(std::string_view) const;
template std::int32_t H5Object::read_attribute<std::int32_t>(std::string_view) const;
template std::int64_t H5Object::read_attribute<std::int64_t>(std::string_view) const;
template std::uint64_t H5Object::read_attribute<std::uint64_t>(std::string_view) const;
template std::string H5Object::read_attribute<std::string>(std::string_view) const;

std::vector<std::string> H5Object::attribute_names() const {
  std::vector<std::string> names;
  hsize_t index = 0;
  check(H5Aiterate2(id(), H5_INDEX_CRT_ORDER, H5_ITER_INC, &index, collect_attribute_name, &names),
        Where{file(), path()}, "H5Aiterate");
  return names;
}

// ---- H5Dataset
// -----------------------------------------------------------------------------------------------------

H5Extent H5Dataset::extent() const {
  const Where here{file(), path()};
  H5Dataspace space(check_id(H5Dget_space(id()), here, "H5Dget_space"));
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank != 1 && rank != 2) reject(here, "dataset of rank " + std::to_string(rank) + ", expected 1 or 2");
  std::array<hsize_t, 2> dims{0, 0};
  check(H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr), here, "H5Sget_simple_extent_dims");
  return H5Extent{dims[0], dims[1]};
}

void H5Dataset::read_numbers(H5T_class_t expected_class, hid_t memory_type, void* out) const {
  const Where here{file(), path()};
  H5Type type(check_id(H5Dget_type(id()), here, "H5Dget_type"));
  if (H5Tget_class(type.id()) != expected_class) reject(here, "dataset of another type class");
  if (extent().size() == 0) return;
  check(H5Dread(id(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out), here, "H5Dread");
}

std::vector<double> H5Dataset::read_doubles() const {
  std::vector<double> values(extent().size());
  read_numbers(H5T_FLOAT, H5T_NATIVE_DOUBLE, values.data());
  return values;
}
std::vector<std::int64_t> H5Dataset::read_int64() const {
  std::vector<std::int64_t> values(extent().size());
  read_numbers(H5T_INTEGER, H5T_NATIVE_INT64, values.data());
  return values;
}
std::vector<std::int32_t> H5Dataset::read_int32() const {
  std::vector<std::int32_t> values(extent().size());
  read_numbers(H5T_INTEGER, H5T_NATIVE_INT32, values.data());
  return values;
}

void H5Dataset::read_rows(std::size_t first, std::size_t count, std::span<double> out) const {
  const Where here{file(), path()};
  const H5Extent shape = extent();
  const std::size_t width = std::max<std::size_t>(1, shape.columns);
  if (first > shape.rows || count > shape.rows - first) {
    reject(here, "rows " + std::to_string(first) + " .. " + std::to_string(first + count) + " of " +
                     std::to_string(shape.rows));
  }
  if (out.size() != count * width) {
    reject(here,
           "a buffer of " + std::to_string(out.size()) + " values for " + std::to_string(count * width));
  }
  H5Type type(check_id(H5Dget_type(id()), here, "H5Dget_type"));
  if (H5Tget_class(type.id()) != H5T_FLOAT) reject(here, "dataset of another type class");
  if (count == 0) return;
  const int rank = shape.columns == 0 ? 1 : 2;
  const std::array<hsize_t, 2> start{first, 0}, size{count, shape.columns};
  H5Dataspace file_space(check_id(H5Dget_space(id()), here, "H5Dget_space"));
  check(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, size.data(), nullptr),
        here, "H5Sselect_hyperslab");
  H5Dataspace memory_space(check_id(H5Screate_simple(rank, size.data(), nullptr), here, "H5Screate_simple"));
  check(H5Dread(id(), H5T_NATIVE_DOUBLE, memory_space.id(), file_space.id(), H5P_DEFAULT, out.data()), here,
        "H5Dread");
}

std::vector<std::string> H5Dataset::read_strings() const {
  const Where here{file(), path()};
  const H5Extent shape = extent();
  if (shape.columns != 0) reject(here, "string dataset is not 1-D");
  H5Type type(check_id(H5Dget_type(id()), here, "H5Dget_type"));
  if (H5Tget_class(type.id()) != H5T_STRING || H5Tis_variable_str(type.id()) != 0)
    reject(here, "not a fixed-length string dataset");
  const std::size_t size = H5Tget_size(type.id());
  std::vector<char> buffer(shape.rows * size);
  if (shape.rows > 0)
    check(H5Dread(id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), here, "H5Dread");
  std::vector<std::string> values;
  values.reserve(shape.rows);
  for (std::size_t row = 0; row < shape.rows; ++row) {
    const char* begin = buffer.data() + row * size;
    values.emplace_back(begin, std::find(begin, begin + size, '\0'));
  }
  return values;
}

// ---- H5Group
// -------------------------------------------------------------------------------------------------------

H5Group H5Group::create_group(std::string_view name) const {
  const Where here{file(), object_path(name)};
  require_link_name(name, here);
  H5PropertyList gcpl = create_plist(H5P_GROUP_CREATE, here);
  set_object_creation(gcpl.id(), here);
  check(H5Pset_link_creation_order(gcpl.id(), kTrackAndIndexOrder), here, "H5Pset_link_creation_order");
  const std::string key(name);
  H5ObjectHandle group(
      check_id(H5Gcreate2(id(), key.c_str(), H5P_DEFAULT, gcpl.id(), H5P_DEFAULT), here, "H5Gcreate"));
  return H5Group(std::move(group), file(), here.object);
}

H5Group H5Group::open_group(std::string_view name) const {
  const Where here{file(), object_path(name)};
  if (!contains(name)) reject(here, "missing group");
  const std::string key(name);
  H5ObjectHandle group(check_id(H5Gopen2(id(), key.c_str(), H5P_DEFAULT), here, "H5Gopen"));
  return H5Group(std::move(group), file(), here.object);
}

H5Dataset H5Group::open_dataset(std::string_view name) const {
  const Where here{file(), object_path(name)};
  if (!contains(name)) reject(here, "missing dataset");
  const std::string key(name);
  H5ObjectHandle dataset(check_id(H5Dopen2(id(), key.c_str(), H5P_DEFAULT), here, "H5Dopen"));
  return H5Dataset(std::move(dataset), file(), here.object);
}

bool H5Group::contains(std::string_view name) const {
  if (!is_link_name(name)) return false;
  const std::string key(name);
  const htri_t exists = H5Lexists(id(), key.c_str(), H5P_DEFAULT);
  if (exists < 0) fail(Where{file(), object_path(name)}, "H5Lexists");
  return exists > 0;
}

void H5Group::remove(std::string_view name) const {
  const std::string key(name);
  check(H5Ldelete(id(), key.c_str(), H5P_DEFAULT), Where{file(), object_path(name)}, "H5Ldelete");
}

std::vector<std::string> H5Group::child_names() const {
  const Where here{file(), path()};
  H5PropertyList gcpl(check_id(H5Gget_create_plist(id()), here, "H5Gget_create_plist"));
  unsigned order_flags = 0;
  check(H5Pget_link_creation_order(gcpl.id(), &order_flags), here, "H5Pget_link_creation_order");
  const H5_index_t index_type =
      (order_flags & H5P_CRT_ORDER_TRACKED) != 0 ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  std::vector<std::string> names;
  hsize_t index = 0;
  check(H5Literate(id(), index_type, H5_ITER_INC, &index, collect_link_name, &names), here, "H5Literate");
  return names;
}

H5Dataset H5Group::create_dataset(std::string_view name, hid_t file_type, H5Extent extent) const {
  const Where here{file(), object_path(name)};
  require_link_name(name, here);
  const H5Dataspace space = simple_space(extent, here);
  H5PropertyList dcpl = create_plist(H5P_DATASET_CREATE, here);
  set_object_creation(dcpl.id(), here);
  const std::size_t element_bytes = H5Tget_size(file_type);
  if (extent.size() * element_bytes >= kH5CompressMinBytes) {
    const std::size_t row_bytes = element_bytes * std::max<std::size_t>(extent.columns, 1);
    const std::array<hsize_t, 2> chunk{
        std::clamp<std::size_t>(kH5ChunkTargetBytes / row_bytes, 1, extent.rows), extent.columns};
    check(H5Pset_chunk(dcpl.id(), extent.columns == 0 ? 1 : 2, chunk.data()), here, "H5Pset_chunk");
    check(H5Pset_shuffle(dcpl.id()), here, "H5Pset_shuffle");
    check(H5Pset_deflate(dcpl.id(), kH5DeflateLevel), here, "H5Pset_deflate");
  }
  const std::string key(name);
  H5ObjectHandle dataset(
      check_id(H5Dcreate2(id(), key.c_str(), file_type, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
               here, "H5Dcreate"));
  return H5Dataset(std::move(dataset), file(), here.object);
}

H5Dataset H5Group::write_numbers(std::string_view name, hid_t file_type, hid_t memory_type,
                                 std::size_t value_count, const void* values, H5Extent extent) const {
  const Where here{file(), object_path(name)};
  if (value_count != extent.size())
    reject(here, std::to_string(value_count) + " values for a dataset of " + std::to_string(extent.size()));
  H5Dataset dataset = create_dataset(name, file_type, extent);
  if (value_count > 0)
    check(H5Dwrite(dataset.id(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values), here, "H5Dwrite");
  return dataset;
}

H5Dataset H5Group::write_dataset(std::string_view name, std::span<const double> values,
                                 H5Extent extent) const {
  return write_numbers(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.size(), values.data(), extent);
}
H5Dataset H5Group::write_dataset(std::string_view name, std::span<const std::int64_t> values,
                                 H5Extent extent) const {
  return write_numbers(name, H5T_STD_I64LE, H5T_NATIVE_INT64, values.size(), values.data(), extent);
}
H5Dataset H5Group::write_dataset(std::string_view name, std::span<const std::int32_t> values,
                                 H5Extent extent) const {
  return write_numbers(name, H5T_STD_I32LE, H5T_NATIVE_INT32, values.size(), values.data(), extent);
}

H5Dataset H5Group::write_strings(std::string_view name, const std::vector<std::string>& values) const {
  const Where here{file(), object_path(name)};
  std::size_t longest = 0;
  for (const auto& value : values) longest = std::max(longest, value.size());
  const std::size_t size = longest + 1;
  const H5Type type = fixed_string_type(size, here);
  std::vector<char> buffer(values.size() * size, '\0');
  for (std::size_t row = 0; row < values.size(); ++row)
    std::copy(values[row].begin(), values[row].end(),
              buffer.begin() + static_cast<std::ptrdiff_t>(row * size));
  H5Dataset dataset = create_dataset(name, type.id(), H5Extent{values.size(), 0});
  if (!values.empty())
    check(H5Dwrite(dataset.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), here, "H5Dwrite");
  return dataset;
}

// ---- H5File
// --------------------------------------------------------------------------------------------------------

H5File H5File::create(const std::filesystem::path& path) {
  silence_error_printing();
  const Where here{path.string(), ""};
  H5PropertyList fcpl = create_plist(H5P_FILE_CREATE, here);
  check(H5Pset_link_creation_order(fcpl.id(), kTrackAndIndexOrder), here, "H5Pset_link_creation_order");
  check(H5Pset_attr_creation_order(fcpl.id(), kTrackAndIndexOrder), here, "H5Pset_attr_creation_order");
  H5PropertyList fapl = create_plist(H5P_FILE_ACCESS, here);
  check(H5Pset_fclose_degree(fapl.id(), H5F_CLOSE_SEMI), here, "H5Pset_fclose_degree");
  H5FileHandle file(
      check_id(H5Fcreate(here.file.c_str(), H5F_ACC_TRUNC, fcpl.id(), fapl.id()), here, "creating the file"));
  return H5File(std::move(file), path);
}

H5File H5File::open(const std::filesystem::path& path, unsigned flags) {
  silence_error_printing();
  const Where here{path.string(), ""};
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) reject(here, "no such file");
  H5PropertyList fapl = create_plist(H5P_FILE_ACCESS, here);
  check(H5Pset_fclose_degree(fapl.id(), H5F_CLOSE_SEMI), here, "H5Pset_fclose_degree");
  H5FileHandle file(check_id(H5Fopen(here.file.c_str(), flags, fapl.id()), here, "opening the file"));
  return H5File(std::move(file), path);
}

H5File H5File::open_read(const std::filesystem::path& path) {
  return open(path, H5F_ACC_RDONLY);
}
H5File H5File::open_read_write(const std::filesystem::path& path) {
  return open(path, H5F_ACC_RDWR);
}

H5Group H5File::root() const {
  const Where here{path_.string(), "/"};
  return H5Group(H5ObjectHandle(check_id(H5Gopen2(handle_.id(), "/", H5P_DEFAULT), here, "H5Gopen")),
                 here.file, here.object);
}

void H5File::close() {
  const Where here{path_.string(), ""};
  check(H5Fflush(handle_.id(), H5F_SCOPE_LOCAL), here, "H5Fflush");
  check(H5Fclose(handle_.id()), here, "closing the file");
  handle_.release();
}

}  // namespace breakup::io
