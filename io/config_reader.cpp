#include "io/config_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace breakup::io {

std::string format_number(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

namespace {

int as_int(toml::source_index index) {
  return static_cast<int>(index);
}

std::string_view type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

/// Levenshtein distance, for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
    }
  }
  return row[b.size()];
}

/// The closest candidate within a small edit distance, or empty.
std::string closest(std::string_view word, const std::set<std::string, std::less<>>& candidates) {
  const std::size_t limit = std::max<std::size_t>(1, std::min<std::size_t>(3, word.size() / 3));
  std::string best;
  std::size_t best_distance = limit + 1;
  for (const std::string& candidate : candidates) {
    const std::size_t distance = edit_distance(word, candidate);
    if (distance < best_distance) {
      best = candidate;
      best_distance = distance;
    }
  }
  return best;
}

std::string join_quoted(std::initializer_list<std::string_view> words) {
  std::string text;
  for (std::string_view word : words) {
    if (!text.empty()) text += ", ";
    text += '"' + std::string(word) + '"';
  }
  return text;
}

std::string join_path(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

}  // namespace

bool Interval::contains(double value) const {
  if (!std::isfinite(value)) return false;
  if (low_open ? !(value > low) : !(value >= low)) return false;
  if (high_open ? !(value < high) : !(value <= high)) return false;
  return true;
}

std::string Interval::describe() const {
  const bool has_low = std::isfinite(low);
  const bool has_high = std::isfinite(high);
  if (has_low && has_high) {
    return std::string("in ") + (low_open ? "(" : "[") + format_number(low) + ", " + format_number(high) +
           (high_open ? ")" : "]");
  }
  if (has_low) return (low_open ? "> " : ">= ") + format_number(low);
  if (has_high) return (high_open ? "< " : "<= ") + format_number(high);
  return "finite";
}

// ---- ConfigDocument ----

ConfigDocument::ConfigDocument(std::string file_name, std::string_view text)
    : file_name_(std::move(file_name)), text_(text) {
  try {
    root_ = toml::parse(text_, file_name_);
  } catch (const toml::parse_error& error) {
    throw InputError(file_name_, as_int(error.source().begin.line), as_int(error.source().begin.column), "",
                     "malformed TOML: " + std::string(error.description()));
  }
}

std::unique_ptr<ConfigDocument> ConfigDocument::load(const std::string& file_name) {
  std::ifstream stream(file_name, std::ios::binary);
  if (!stream) throw InputError(file_name, 0, 0, "", "cannot open the file for reading");
  std::ostringstream text;
  text << stream.rdbuf();
  if (stream.bad()) throw InputError(file_name, 0, 0, "", "cannot read the file");
  return std::make_unique<ConfigDocument>(file_name, text.str());
}

ConfigTable ConfigDocument::root() {
  return make_table(root_, "", "");
}

ConfigTable ConfigDocument::make_table(const toml::table& table, std::string path, std::string schema_path) {
  tables_.try_emplace(&table, TableRecord{path, {}});
  return ConfigTable(*this, table, std::move(path), std::move(schema_path));
}

void ConfigDocument::reject_unread_keys() const {
  struct Unread {
    const toml::key* key;
    const TableRecord* table;
  };
  std::vector<Unread> unread;
  const auto collect = [&](const toml::table& table, const auto& self) -> void {
    const auto record = tables_.find(&table);
    for (auto&& [key, value] : table) {
      if (read_nodes_.count(&value) == 0) {
        unread.push_back({&key, record == tables_.end() ? nullptr : &record->second});
      } else if (const toml::table* sub_table = value.as_table()) {
        self(*sub_table, self);
      } else if (const toml::array* array = value.as_array()) {
        for (const toml::node& element : *array) {
          if (const toml::table* element_table = element.as_table()) self(*element_table, self);
        }
      }
    }
  };
  collect(root_, collect);
  if (unread.empty()) return;

  const auto position = [](const Unread& entry) {
    return std::make_tuple(entry.key->source().begin.line, entry.key->source().begin.column);
  };
  const Unread& first =
      *std::min_element(unread.begin(), unread.end(),
                        [&](const Unread& a, const Unread& b) { return position(a) < position(b); });
  std::string message = "unknown key";
  if (first.table != nullptr && !first.table->looked_up.empty()) {
    const std::string suggestion = closest(first.key->str(), first.table->looked_up);
    if (!suggestion.empty()) {
      message += " (did you mean '" + suggestion + "'?)";
    } else {
      std::string accepted;
      for (const std::string& name : first.table->looked_up)
        accepted += (accepted.empty() ? "" : ", ") + name;
      message += "; keys accepted here: " + accepted;
    }
  }
  if (unread.size() > 1) message += " (and " + std::to_string(unread.size() - 1) + " more unknown keys)";
  throw InputError(
      file_name_, as_int(first.key->source().begin.line), as_int(first.key->source().begin.column),
      join_path(first.table == nullptr ? std::string() : first.table->path, first.key->str()), message);
}

// ---- ConfigTable: look-ups ----

bool ConfigTable::reads(Reading reading, KeyKind kind) {
  switch (reading) {
    case Reading::presence:
      return true;
    case Reading::number:
      return kind == KeyKind::number;
    case Reading::integer:
      return kind == KeyKind::integer;
    case Reading::boolean:
      return kind == KeyKind::boolean;
    case Reading::string:
      return kind == KeyKind::string || kind == KeyKind::string_or_table;
    case Reading::string_array:
      return kind == KeyKind::string_array;
    case Reading::vector3:
      return kind == KeyKind::vector3;
    case Reading::vector4:
      return kind == KeyKind::vector4;
    case Reading::pairs:
      return kind == KeyKind::pairs;
    case Reading::table:
      return kind == KeyKind::table || kind == KeyKind::string_or_table;
    case Reading::table_array:
      return kind == KeyKind::table_array;
  }
  return false;
}

const toml::node* ConfigTable::look_up(std::string_view key, Reading reading) const {
  std::string schema_path = schema(key);
  if (!document_->schema_.empty()) {
    const SchemaKey* entry = find_key(document_->schema_, schema_path);
    if (entry == nullptr) {
      throw std::logic_error(document_->file_name_ + ": the reader looks up " + schema_path +
                             ", which is not in its schema (io/case_schema.cpp)");
    }
    if (!reads(reading, entry->kind)) {
      throw std::logic_error(document_->file_name_ + ": the reader reads " + schema_path +
                             " as another kind than its schema's (io/case_schema.cpp)");
    }
  }
  document_->tables_.at(table_).looked_up.emplace(key);
  document_->looked_up_schema_paths_.insert(std::move(schema_path));
  return table_->get(key);
}

const toml::node& ConfigTable::read(std::string_view key, Reading reading) const {
  const toml::node* node = look_up(key, reading);
  if (node == nullptr) throw missing(key);
  document_->read_nodes_.insert(node);
  return *node;
}

const toml::node* ConfigTable::read_optional(std::string_view key, Reading reading) const {
  const toml::node* node = look_up(key, reading);
  if (node != nullptr) document_->read_nodes_.insert(node);
  return node;
}

InputError ConfigTable::missing(std::string_view key) const {
  // A required key that is absent is most often misspelled: point at the misspelling if there is one.
  const auto& looked_up = document_->tables_.at(table_).looked_up;
  for (auto&& [present_key, value] : *table_) {
    const std::string name(present_key.str());
    if (looked_up.count(name) != 0 || document_->read_nodes_.count(&value) != 0) continue;
    if (edit_distance(name, key) <= std::max<std::size_t>(1, std::min<std::size_t>(3, key.size() / 3))) {
      return InputError(document_->file_name_, as_int(present_key.source().begin.line),
                        as_int(present_key.source().begin.column), path(name),
                        "unknown key (did you mean '" + std::string(key) + "', which is required here?)");
    }
  }
  const auto [line, column] = location({});
  return InputError(document_->file_name_, line, column, path(key), "missing required key");
}

InputError ConfigTable::wrong_type(std::string_view key, const toml::node& node,
                                   std::string_view expected) const {
  return error_at(node, path(key),
                  "expected " + std::string(expected) + ", got " + std::string(type_name(node)));
}

InputError ConfigTable::error_at(const toml::node& node, const std::string& key_path,
                                 const std::string& message) const {
  return InputError(document_->file_name_, as_int(node.source().begin.line),
                    as_int(node.source().begin.column), key_path, message);
}

InputError ConfigTable::error(std::string_view key, const std::string& message) const {
  const auto [line, column] = location(key);
  return InputError(document_->file_name_, line, column, path(key), message);
}

InputError ConfigTable::error_here(const std::string& message) const {
  const auto [line, column] = location({});
  return InputError(document_->file_name_, line, column, path_, message);
}

std::pair<int, int> ConfigTable::location(std::string_view key) const {
  if (const toml::node* node = key.empty() ? nullptr : table_->get(key)) {
    return {as_int(node->source().begin.line), as_int(node->source().begin.column)};
  }
  if (path_.empty()) return {0, 0};  // the root table has no position worth naming
  return {as_int(table_->source().begin.line), as_int(table_->source().begin.column)};
}

std::string ConfigTable::path(std::string_view key) const {
  return join_path(path_, key);
}
std::string ConfigTable::schema(std::string_view key) const {
  return join_path(schema_path_, key);
}

bool ConfigTable::contains(std::string_view key) const {
  return look_up(key, Reading::presence) != nullptr;
}

bool ConfigTable::is_table(std::string_view key) const {
  const toml::node* node = look_up(key, Reading::presence);
  return node != nullptr && node->is_table();
}

bool ConfigTable::is_string(std::string_view key) const {
  const toml::node* node = look_up(key, Reading::presence);
  return node != nullptr && node->is_string();
}

// ---- ConfigTable: typed values ----

double ConfigTable::to_number(std::string_view key, const toml::node& node, Interval range) const {
  double value = 0.0;
  if (const auto* floating = node.as_floating_point()) {
    value = floating->get();
  } else if (const auto* integer = node.as_integer()) {
    value = static_cast<double>(integer->get());
  } else {
    throw wrong_type(key, node, "a number");
  }
  if (!range.contains(value)) {
    throw error_at(node, path(key),
                   "value " + format_number(value) + " out of range: must be " + range.describe());
  }
  return value;
}

std::int64_t ConfigTable::to_integer(std::string_view key, const toml::node& node, std::int64_t min,
                                     std::int64_t max) const {
  const auto* integer = node.as_integer();
  if (integer == nullptr) throw wrong_type(key, node, "an integer");
  const std::int64_t value = integer->get();
  if (value < min || value > max) {
    throw error_at(node, path(key),
                   "value " + std::to_string(value) + " out of range: must be in [" + std::to_string(min) +
                       ", " + std::to_string(max) + "]");
  }
  return value;
}

double ConfigTable::number(std::string_view key, Interval range) const {
  return to_number(key, read(key, Reading::number), range);
}

double ConfigTable::number_or(std::string_view key, double fallback, Interval range) const {
  const toml::node* node = read_optional(key, Reading::number);
  return node == nullptr ? fallback : to_number(key, *node, range);
}

std::optional<double> ConfigTable::optional_number(std::string_view key, Interval range) const {
  const toml::node* node = read_optional(key, Reading::number);
  if (node == nullptr) return std::nullopt;
  return to_number(key, *node, range);
}

std::int64_t ConfigTable::integer(std::string_view key, std::int64_t min, std::int64_t max) const {
  return to_integer(key, read(key, Reading::integer), min, max);
}

std::int64_t ConfigTable::integer_or(std::string_view key, std::int64_t fallback, std::int64_t min,
                                     std::int64_t max) const {
  const toml::node* node = read_optional(key, Reading::integer);
  return node == nullptr ? fallback : to_integer(key, *node, min, max);
}

bool ConfigTable::boolean_or(std::string_view key, bool fallback) const {
  const toml::node* node = read_optional(key, Reading::boolean);
  if (node == nullptr) return fallback;
  const auto* boolean = node->as_boolean();
  if (boolean == nullptr) throw wrong_type(key, *node, "a boolean (true or false)");
  return boolean->get();
}

std::string ConfigTable::string(std::string_view key) const {
  const toml::node& node = read(key, Reading::string);
  const auto* text = node.as_string();
  if (text == nullptr) throw wrong_type(key, node, "a string");
  if (text->get().empty()) throw error_at(node, path(key), "must not be empty");
  return text->get();
}

std::optional<std::string> ConfigTable::optional_string(std::string_view key) const {
  if (!contains(key)) return std::nullopt;
  return string(key);
}

std::size_t ConfigTable::choice(std::string_view key, std::initializer_list<std::string_view> options) const {
  const std::string value = string(key);
  const auto found = std::find(options.begin(), options.end(), value);
  if (found == options.end()) {
    throw error(key, "unknown value \"" + value + "\"; expected one of " + join_quoted(options));
  }
  return static_cast<std::size_t>(found - options.begin());
}

std::size_t ConfigTable::choice_or(std::string_view key, std::size_t fallback,
                                   std::initializer_list<std::string_view> options) const {
  return contains(key) ? choice(key, options) : fallback;
}

std::vector<double> ConfigTable::numbers(std::string_view key, const toml::node& node, std::size_t count,
                                         Interval range) const {
  const toml::array* array = node.as_array();
  if (array == nullptr) throw wrong_type(key, node, "an array of " + std::to_string(count) + " numbers");
  if (array->size() != count) {
    throw error_at(node, path(key),
                   "expected " + std::to_string(count) + " numbers, got " + std::to_string(array->size()));
  }
  std::vector<double> values;
  values.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::string element_key = std::string(key) + "[" + std::to_string(i) + "]";
    values.push_back(to_number(element_key, (*array)[i], range));
  }
  return values;
}

std::array<double, 3> ConfigTable::vector3(std::string_view key, Interval range) const {
  const std::vector<double> values = numbers(key, read(key, Reading::vector3), 3, range);
  return {values[0], values[1], values[2]};
}

std::optional<std::array<double, 3>> ConfigTable::optional_vector3(std::string_view key,
                                                                   Interval range) const {
  if (!contains(key)) return std::nullopt;
  return vector3(key, range);
}

std::array<double, 4> ConfigTable::vector4(std::string_view key, Interval range) const {
  const std::vector<double> values = numbers(key, read(key, Reading::vector4), 4, range);
  return {values[0], values[1], values[2], values[3]};
}

std::vector<std::pair<double, double>> ConfigTable::ascending_pairs(std::string_view key, Interval x_range,
                                                                    Interval y_range) const {
  const toml::node& node = read(key, Reading::pairs);
  const toml::array* array = node.as_array();
  if (array == nullptr || array->empty()) throw wrong_type(key, node, "a non-empty array of [x, y] pairs");
  std::vector<std::pair<double, double>> pairs;
  pairs.reserve(array->size());
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string element_key = std::string(key) + "[" + std::to_string(i) + "]";
    const toml::node& element = (*array)[i];
    const toml::array* pair = element.as_array();
    if (pair == nullptr || pair->size() != 2) throw wrong_type(element_key, element, "an [x, y] pair");
    const double x = to_number(element_key + "[0]", (*pair)[0], x_range);
    const double y = to_number(element_key + "[1]", (*pair)[1], y_range);
    if (!pairs.empty() && !(x > pairs.back().first)) {
      throw error_at(element, path(element_key),
                     "x values must be strictly ascending (" + format_number(x) + " follows " +
                         format_number(pairs.back().first) + ")");
    }
    pairs.emplace_back(x, y);
  }
  return pairs;
}

std::vector<std::pair<std::string, std::pair<int, int>>> ConfigTable::string_array(
    std::string_view key, std::string_view noun) const {
  const toml::node* node = look_up(key, Reading::string_array);
  const toml::array* array = node == nullptr ? nullptr : node->as_array();
  if (array == nullptr) {
    if (node == nullptr) throw error(key, "missing required key");
    throw error(key, "expected an array of " + std::string(noun) + "s");
  }
  document_->read_nodes_.insert(node);
  std::vector<std::pair<std::string, std::pair<int, int>>> strings;
  for (const toml::node& element : *array) {
    const auto text = element.value<std::string>();
    const std::pair<int, int> where{as_int(element.source().begin.line),
                                    as_int(element.source().begin.column)};
    if (!text || text->empty()) {
      throw InputError(document_->file_name_, where.first, where.second, path(key),
                       "expected a non-empty " + std::string(noun) + " (a string)");
    }
    strings.emplace_back(*text, where);
  }
  return strings;
}

// ---- ConfigTable: nested tables ----

ConfigTable ConfigTable::table(std::string_view key) const {
  const toml::node& node = read(key, Reading::table);
  const toml::table* sub_table = node.as_table();
  if (sub_table == nullptr) throw wrong_type(key, node, "a table");
  return document_->make_table(*sub_table, path(key), schema(key));
}

std::optional<ConfigTable> ConfigTable::optional_table(std::string_view key) const {
  if (!contains(key)) return std::nullopt;
  return table(key);
}

std::vector<ConfigTable> ConfigTable::table_array(std::string_view key) const {
  const toml::node& node = read(key, Reading::table_array);
  const toml::array* array = node.as_array();
  const std::string expected = "a non-empty array of tables ([[" + path(key) + "]])";
  if (array == nullptr || array->empty()) throw wrong_type(key, node, expected);
  std::vector<ConfigTable> tables;
  tables.reserve(array->size());
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string element_key = std::string(key) + "[" + std::to_string(i) + "]";
    const toml::table* element = (*array)[i].as_table();
    if (element == nullptr) throw wrong_type(element_key, (*array)[i], "a table");
    tables.push_back(document_->make_table(*element, path(element_key), schema(key) + "[]"));
  }
  return tables;
}

std::vector<std::pair<std::string, ConfigTable>> ConfigTable::named_tables(
    std::string_view name_in_paths) const {
  const std::string element_schema = schema(name_in_paths);
  if (!document_->schema_.empty()) {
    const SchemaKey* entry = find_key(document_->schema_, element_schema);
    if (entry == nullptr || entry->kind != KeyKind::table) {
      throw std::logic_error(document_->file_name_ + ": the reader reads the tables " + element_schema +
                             ", which are not tables of its schema (io/case_schema.cpp)");
    }
  }
  std::vector<std::pair<std::string, ConfigTable>> tables;
  for (auto&& [key, value] : *table_) {
    const std::string name(key.str());
    document_->tables_.at(table_).looked_up.emplace(name);
    document_->read_nodes_.insert(&value);
    const toml::table* sub_table = value.as_table();
    if (sub_table == nullptr) throw wrong_type(name, value, "a table");
    tables.emplace_back(name, document_->make_table(*sub_table, path(name), element_schema));
  }
  return tables;
}

}  // namespace breakup::io
