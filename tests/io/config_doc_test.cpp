// docs/config.md cannot drift from the schema the readers read (io/case_schema.hpp): the key column of its
// tables equals the case and material schemas' keys, as sets, in both directions, and each key's type and
// unit columns say what its schema row says (the type column's shape is the row's kind; the unit column is
// the unit in the key's name, or "—" for a key without one).
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/case_file.hpp"
#include "io/case_schema.hpp"
#include "io/config_reader.hpp"
#include "io/materials.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

/// One row of a key table: its cells with the surrounding blanks removed, the key without backticks.
struct DocumentedKey {
  std::string key;
  std::string type;
  std::string unit;
  std::string line;
};

std::string trimmed(const std::string& text) {
  const auto begin = text.find_first_not_of(' ');
  if (begin == std::string::npos) return {};
  return text.substr(begin, text.find_last_not_of(' ') - begin + 1);
}

/// The rows of every table whose header row starts with "| key |".
std::vector<DocumentedKey> documented_keys(const std::filesystem::path& markdown) {
  std::ifstream in(markdown);
  EXPECT_TRUE(in.good()) << markdown;
  std::vector<DocumentedKey> keys;
  bool in_key_table = false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| key |", 0) == 0) {
      in_key_table = true;
      continue;
    }
    if (line.rfind("|", 0) != 0) {
      in_key_table = false;
      continue;
    }
    if (!in_key_table || line.rfind("|---", 0) == 0) continue;
    std::vector<std::string> cells;
    for (std::size_t start = 1, bar; cells.size() < 3 && (bar = line.find('|', start)) != std::string::npos;
         start = bar + 1) {
      cells.push_back(trimmed(line.substr(start, bar - start)));
    }
    const bool key_cell = !cells.empty() && cells[0].size() > 2 && cells[0].front() == '`' &&
                          cells[0].back() == '`' && cells[0].find('`', 1) == cells[0].size() - 1;
    EXPECT_TRUE(key_cell && cells.size() == 3) << "key row without a `key`, a type and a unit: " << line;
    if (!key_cell || cells.size() != 3) continue;
    keys.push_back({cells[0].substr(1, cells[0].size() - 2), cells[1], cells[2], line});
  }
  return keys;
}

/// The kind a type cell names, by the words it starts with ("number in [0, 1]" is a number); nullopt for a
/// cell that names none.
std::optional<KeyKind> documented_kind(const std::string& type) {
  static const std::vector<std::pair<std::string, KeyKind>> prefixes{
      {"array of tables", KeyKind::table_array},
      {"array of strings", KeyKind::string_array},
      {"array of [", KeyKind::pairs},
      {"[3 numbers]", KeyKind::vector3},
      {"[4 numbers]", KeyKind::vector4},
      {"string or table", KeyKind::string_or_table},
      {"table or `\"none\"`", KeyKind::string_or_table},
      {"number", KeyKind::number},
      {"integer", KeyKind::integer},
      {"string", KeyKind::string},
      {"boolean", KeyKind::boolean},
      {"table", KeyKind::table},
  };
  for (const auto& [prefix, kind] : prefixes) {
    if (type.rfind(prefix, 0) == 0) return kind;
  }
  return std::nullopt;
}

/// The schema of both files, by key path.
std::map<std::string, SchemaKey> schema_keys() {
  std::map<std::string, SchemaKey> keys;
  for (const auto schema : {case_schema(), material_schema()}) {
    for (const SchemaKey& key : schema) keys.emplace(std::string(key.path), key);
  }
  return keys;
}

TEST(ConfigDoc, KeyTablesEqualTheParsersKeys) {
  const std::vector<DocumentedKey> rows = documented_keys(test::source_dir() / "docs/config.md");
  std::set<std::string> documented;
  for (const DocumentedKey& row : rows)
    EXPECT_TRUE(documented.insert(row.key).second) << "documented twice: " << row.key;

  std::set<std::string> parsed;
  for (const std::string& key : case_keys()) parsed.insert(key);
  for (const std::string& key : material_keys()) parsed.insert(key);
  EXPECT_EQ(parsed.size(), schema_keys().size());

  for (const std::string& key : parsed) EXPECT_EQ(documented.count(key), 1u) << "not documented: " << key;
  for (const std::string& key : documented)
    EXPECT_EQ(parsed.count(key), 1u) << "documented, not parsed: " << key;
  EXPECT_GT(parsed.size(), 70u);  // sanity: the tables were found at all
}

TEST(ConfigDoc, TypeColumnsNameTheSchemasKinds) {
  const std::map<std::string, SchemaKey> schema = schema_keys();
  std::size_t checked = 0;
  for (const DocumentedKey& row : documented_keys(test::source_dir() / "docs/config.md")) {
    const auto found = schema.find(row.key);
    if (found == schema.end()) continue;  // KeyTablesEqualTheParsersKeys reports it
    const std::optional<KeyKind> kind = documented_kind(row.type);
    ASSERT_TRUE(kind.has_value()) << "a type the test does not know: " << row.line;
    EXPECT_EQ(static_cast<int>(*kind), static_cast<int>(found->second.kind))
        << row.key << " is documented as \"" << row.type << "\", another kind than its schema row's";
    ++checked;
  }
  EXPECT_EQ(checked, schema.size());
}

TEST(ConfigDoc, UnitColumnsNameTheUnitInTheKey) {
  const std::map<std::string, SchemaKey> schema = schema_keys();
  for (const DocumentedKey& row : documented_keys(test::source_dir() / "docs/config.md")) {
    if (schema.count(row.key) == 0) continue;
    const std::string unit(unit_of(row.key));
    if (unit.empty()) {
      EXPECT_EQ(row.unit, "—") << row.key << " has no unit in its name";
      continue;
    }
    // The unit itself, or followed by more words: "m per file unit", "K, J/(kg K)" (a table's columns).
    const bool names_it =
        row.unit == unit || row.unit.rfind(unit + " ", 0) == 0 || row.unit.rfind(unit + ",", 0) == 0;
    EXPECT_TRUE(names_it) << row.key << ": unit column \"" << row.unit << "\", its name says " << unit;
  }
}

// The schema's own rules (io/case_schema.cpp checks them at compile time) seen from outside: the override
// widths and the unit suffixes.
TEST(CaseSchema, WidthsAndUnits) {
  EXPECT_EQ(numeric_width(find_key(case_schema(), "initial.attitude.quaternion_wxyz")->kind), 4u);
  EXPECT_EQ(numeric_width(find_key(case_schema(), "component[].position_m")->kind), 3u);
  EXPECT_EQ(numeric_width(find_key(case_schema(), "collision.max_contacts")->kind), 1u);
  EXPECT_EQ(numeric_width(find_key(case_schema(), "engine.shadowing")->kind), 0u);
  EXPECT_EQ(find_key(case_schema(), "initial.attitude.quaternion"), nullptr);
  EXPECT_EQ(unit_of("initial.velocity_m_s"), "m/s");
  EXPECT_EQ(unit_of("initial.angular_velocity_deg_s"), "deg/s");
  EXPECT_EQ(unit_of("engine.max_steps"), "");
  EXPECT_EQ(unit_of("<material>.cp_J_kgK_by_K"), "K");
  for (const SchemaKey& key : case_schema()) {
    if (!unit_of(key.path).empty()) {
      EXPECT_GT(numeric_width(key.kind), 0u) << key.path;
    }
  }
}

// The readers look keys up through their schema: a key the schema lacks, or read as another kind, is the
// reader's bug (std::logic_error), whatever the file holds; without a schema any key may be read.
TEST(CaseSchema, AReadOutsideTheSchemaIsALogicError) {
  static constexpr std::array<SchemaKey, 3> kSchema{{
      {"section", KeyKind::table},
      {"section.length_m", KeyKind::number},
      {"section.label", KeyKind::string},
  }};
  ConfigDocument document("schema.toml", "[section]\nlength_m = 2.5\nlabel = \"x\"\n");
  document.use_schema(kSchema);
  const ConfigTable section = document.root().table("section");
  EXPECT_EQ(section.number("length_m", Interval::positive()), 2.5);
  EXPECT_EQ(section.string("label"), "x");
  EXPECT_THROW(section.contains("width_m"), std::logic_error);
  EXPECT_THROW(section.number_or("width_m", 1.0, Interval::positive()), std::logic_error);
  EXPECT_THROW(section.string("length_m"), std::logic_error);
  EXPECT_THROW(section.integer_or("length_m", 1, 0, 10), std::logic_error);
  EXPECT_THROW(document.root().table_array("section"), std::logic_error);

  ConfigDocument free("free.toml", "[section]\nlength_m = 2.5\n");
  EXPECT_EQ(free.root().table("section").number_or("width_m", 1.0, Interval::positive()), 1.0);
}

}  // namespace
}  // namespace breakup::io
