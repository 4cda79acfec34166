#pragma once
// The one schema of the case file and of the material library: every key path the readers accept, with the
// shape of its value. The readers look keys up through it (ConfigDocument::use_schema: a look-up of a key
// that is not in it, or with an accessor of another kind, is a logic_error), overrides take their widths
// from it, case_keys() and material_keys() list it, and tests/io/config_doc_test.cpp checks the key
// tables of docs/config.md against it. Adding a key is one row in io/case_schema.cpp (plus its reader
// call and its documentation row).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <utility>

namespace breakup::io {

/// The shape of a key's value in the file, as docs/config.md's type column names it.
enum class KeyKind : std::uint8_t {
  table,            ///< a [section] or an inline table
  table_array,      ///< [[section]] elements
  string_or_table,  ///< a string or a table: environment.atmosphere, a trigger ("none" or a table)
  string,
  string_array,  ///< an array of strings: joint[].components
  boolean,
  number,   ///< integer or float
  integer,  ///< integer only
  vector3,  ///< an array of 3 numbers
  vector4,  ///< an array of 4 numbers
  pairs,    ///< an array of [x, y] number pairs
};

/// How many numbers a value of `kind` is (what an override of the key gives): 0 for a key that takes none.
constexpr std::size_t numeric_width(KeyKind kind) {
  switch (kind) {
    case KeyKind::number:
    case KeyKind::integer:
      return 1;
    case KeyKind::vector3:
      return 3;
    case KeyKind::vector4:
      return 4;
    default:
      return 0;
  }
}

/// One key of the schema.
struct SchemaKey {
  /// Key path with "[]" after an array of tables: "component[].shape.radius_m". Material keys stand
  /// "<material>" for the material's name.
  std::string_view path;
  KeyKind kind;
  /// For a table_array: the key naming an element in an override's path ("joint.<name>...").
  std::string_view element_name{};
  /// Sibling keys an override of this key removes: the alternatives the reader rejects next to it.
  std::array<std::string_view, 3> replaces{};
};

/// Every key of a case file, sections and inline tables included, in docs/config.md's order of sections.
std::span<const SchemaKey> case_schema();
/// Every key of a material library.
std::span<const SchemaKey> material_schema();

/// The key at `path` in `schema`, or nullptr.
const SchemaKey* find_key(std::span<const SchemaKey> schema, std::string_view path);

/// The unit a key's name carries in its last suffix ("m" for "slop_m", "m/s" for "velocity_m_s", "K" for
/// "emissivity_by_K"), as docs/config.md writes it; empty for a key without one. Keys with a unit are
/// numeric (checked at compile time in io/case_schema.cpp).
constexpr std::string_view unit_of(std::string_view path) {
  constexpr std::array<std::pair<std::string_view, std::string_view>, 12> suffixes{{
      {"_by_K", "K"},  // a table against temperature: its first column's unit
      {"_kg_m3", "kg/m³"},
      {"_deg_s", "deg/s"},
      {"_m_s", "m/s"},
      {"_J_kg", "J/kg"},
      {"_m2", "m²"},
      {"_km", "km"},
      {"_kg", "kg"},
      {"_deg", "deg"},
      {"_m", "m"},
      {"_s", "s"},
      {"_K", "K"},
  }};
  for (const auto& [suffix, unit] : suffixes) {
    if (path.size() > suffix.size() && path.substr(path.size() - suffix.size()) == suffix) return unit;
  }
  return {};
}

}  // namespace breakup::io
