#pragma once
// A strict typed reader over toml++: every value read is type- and range-checked, required keys have no
// defaults, and every key nobody read is an error with file:line:column and its full key path.
#include <array>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "io/case_schema.hpp"
#include "io/errors.hpp"

namespace breakup::io {

/// Shortest text that reads back as `value` ("2700", "1e-08"), for messages and descriptions.
std::string format_number(double value);

/// An interval of accepted values for a range check; values must also be finite.
struct Interval {
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
  bool low_open = false;   ///< low itself excluded
  bool high_open = false;  ///< high itself excluded

  static Interval any() { return {}; }
  static Interval positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Interval non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Interval closed(double a, double b) { return {a, b, false, false}; }
  static Interval open(double a, double b) { return {a, b, true, true}; }

  bool contains(double value) const;
  std::string describe() const;  ///< e.g. "> 0", "in [0, 1]"
};

class ConfigDocument;

/// One TOML table of a document. A cheap handle: copies refer to the same table and the same record of
/// which keys were read. Key paths in errors are full paths with array indices,
/// "component[0].shape.radius_m".
class ConfigTable {
 public:
  double number(std::string_view key, Interval range) const;  ///< required; integers accepted
  double number_or(std::string_view key, double fallback, Interval range) const;
  std::optional<double> optional_number(std::string_view key, Interval range) const;

  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max) const;  ///< required
  std::int64_t integer_or(std::string_view key, std::int64_t fallback, std::int64_t min,
                          std::int64_t max) const;

  bool boolean_or(std::string_view key, bool fallback) const;

  std::string string(std::string_view key) const;  ///< required, non-empty
  std::optional<std::string> optional_string(std::string_view key) const;

  /// A string that must be one of `options`; returns its index in `options`.
  std::size_t choice(std::string_view key, std::initializer_list<std::string_view> options) const;
  std::size_t choice_or(std::string_view key, std::size_t fallback,
                        std::initializer_list<std::string_view> options) const;

  /// An array of exactly 3 numbers, each in `range`.
  std::array<double, 3> vector3(std::string_view key, Interval range) const;
  std::optional<std::array<double, 3>> optional_vector3(std::string_view key, Interval range) const;
  /// An array of exactly 4 numbers.
  std::array<double, 4> vector4(std::string_view key, Interval range) const;

  /// A non-empty array of [x, y] pairs with x strictly ascending, x in `x_range`, y in `y_range`.
  std::vector<std::pair<double, double>> ascending_pairs(std::string_view key, Interval x_range,
                                                         Interval y_range) const;

  /// A required array of non-empty strings, each with its source (line, column); `noun` names an element
  /// in errors: "expected an array of <noun>s", "expected a non-empty <noun> (a string)".
  std::vector<std::pair<std::string, std::pair<int, int>>> string_array(std::string_view key,
                                                                        std::string_view noun) const;

  ConfigTable table(std::string_view key) const;  ///< required (inline or standard table)
  std::optional<ConfigTable> optional_table(std::string_view key) const;
  /// A non-empty array of tables ([[key]] or [{...}, ...]); element i has the path "key[i]".
  std::vector<ConfigTable> table_array(std::string_view key) const;
  /// Every entry of this table as a named sub-table, e.g. the materials of a library. `name_in_paths`
  /// stands for the entry's name in the schema's key paths: "<material>" in "<material>.density_kg_m3".
  std::vector<std::pair<std::string, ConfigTable>> named_tables(std::string_view name_in_paths) const;

  bool contains(std::string_view key) const;   ///< counts as a look-up, not as a read
  bool is_table(std::string_view key) const;   ///< present and a table
  bool is_string(std::string_view key) const;  ///< present and a string

  /// Full key path of `key` in this table.
  std::string path(std::string_view key) const;
  /// An InputError at `key` (its value's position if present, else this table's position).
  InputError error(std::string_view key, const std::string& message) const;
  /// An InputError at this table's position.
  InputError error_here(const std::string& message) const;

  /// Source line of `key` (this table's line when absent), for errors raised later (e.g. by a mesh file).
  std::pair<int, int> location(std::string_view key) const;

 private:
  friend class ConfigDocument;
  ConfigTable(ConfigDocument& document, const toml::table& table, std::string path, std::string schema_path)
      : document_(&document), table_(&table), path_(std::move(path)), schema_path_(std::move(schema_path)) {}

  /// What an accessor reads a key as, checked against the document's schema (ConfigDocument::use_schema).
  enum class Reading : std::uint8_t {
    presence,  ///< contains, is_table, is_string: any kind
    number,
    integer,
    boolean,
    string,
    string_array,
    vector3,
    vector4,
    pairs,
    table,
    table_array,
  };
  /// Records the look-up; nullptr if absent. Under a schema, a key path it does not have, or of a kind
  /// `reading` does not read, is a std::logic_error.
  static bool reads(Reading reading, KeyKind kind);  ///< true if `reading` reads a value of `kind`
  const toml::node* look_up(std::string_view key, Reading reading) const;
  const toml::node& read(std::string_view key, Reading reading) const;  ///< required: missing -> InputError
  const toml::node* read_optional(std::string_view key, Reading reading) const;
  InputError missing(std::string_view key) const;
  InputError error_at(const toml::node& node, const std::string& key_path, const std::string& message) const;
  std::vector<double> numbers(std::string_view key, const toml::node& node, std::size_t count,
                              Interval range) const;
  InputError wrong_type(std::string_view key, const toml::node& node, std::string_view expected) const;
  double to_number(std::string_view key, const toml::node& node, Interval range) const;
  std::int64_t to_integer(std::string_view key, const toml::node& node, std::int64_t min,
                          std::int64_t max) const;
  std::string schema(std::string_view key) const;

  ConfigDocument* document_;
  const toml::table* table_;
  std::string path_;         ///< e.g. "component[0].shape"; empty at the root
  std::string schema_path_;  ///< e.g. "component[].shape"
};

/// A parsed TOML file plus the record of which of its values were read.
class ConfigDocument {
 public:
  /// Parses `text`; `file_name` is used in errors. Malformed TOML -> InputError at the parser's position.
  ConfigDocument(std::string file_name, std::string_view text);
  ConfigDocument(const ConfigDocument&) = delete;
  ConfigDocument& operator=(const ConfigDocument&) = delete;

  /// Reads the whole file; an unreadable file -> InputError naming it.
  static std::unique_ptr<ConfigDocument> load(const std::string& file_name);

  ConfigTable root();
  const std::string& file_name() const { return file_name_; }
  const std::string& text() const { return text_; }

  /// Every look-up from now on must be of a key path in `schema`, read as its kind: a reader that asks
  /// for anything else throws std::logic_error (a bug in the reader, whatever the file holds). The schema
  /// must outlive the document.
  void use_schema(std::span<const SchemaKey> schema) { schema_ = schema; }

  /// Throws an InputError for the first value (in file order) nobody read: an unknown or misplaced key,
  /// with a "did you mean" from the keys looked up in the same table.
  void reject_unread_keys() const;

  /// Schema paths of every key looked up so far, present or not ("component[].shape.radius_m").
  const std::set<std::string>& keys_looked_up() const { return looked_up_schema_paths_; }

 private:
  friend class ConfigTable;
  struct TableRecord {
    std::string path;
    std::set<std::string, std::less<>> looked_up;  ///< key names asked for in this table
  };
  ConfigTable make_table(const toml::table& table, std::string path, std::string schema_path);

  std::string file_name_;
  std::string text_;
  toml::table root_;
  std::map<const toml::table*, TableRecord> tables_;  ///< every table handed out
  std::set<const toml::node*> read_nodes_;
  std::set<std::string> looked_up_schema_paths_;
  std::span<const SchemaKey> schema_;  ///< empty: any key may be looked up
};

}  // namespace breakup::io
