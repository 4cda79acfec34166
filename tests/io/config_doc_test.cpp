// docs/config.md cannot drift from the parser: the key column of its tables equals case_keys() plus
// material_keys(), as sets, in both directions.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>

#include "io/case_file.hpp"
#include "io/materials.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

/// The first column of every table whose header row starts with "| key |", with the backticks removed.
std::vector<std::string> documented_keys(const std::filesystem::path& markdown) {
  std::ifstream in(markdown);
  EXPECT_TRUE(in.good()) << markdown;
  std::vector<std::string> keys;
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
    const auto open = line.find('`');
    const auto close = line.find('`', open + 1);
    const auto cell_end = line.find('|', 1);
    EXPECT_TRUE(open != std::string::npos && close != std::string::npos && close < cell_end)
        << "key cell without a `key`: " << line;
    if (open == std::string::npos || close == std::string::npos) continue;
    keys.push_back(line.substr(open + 1, close - open - 1));
  }
  return keys;
}

TEST(ConfigDoc, KeyTablesEqualTheParsersKeys) {
  const std::vector<std::string> listed = documented_keys(test::source_dir() / "docs/config.md");
  const std::set<std::string> documented(listed.begin(), listed.end());
  EXPECT_EQ(documented.size(), listed.size()) << "a key is documented twice";

  std::set<std::string> parsed;
  for (const std::string& key : case_keys()) parsed.insert(key);
  for (const std::string& key : material_keys()) parsed.insert(key);

  for (const std::string& key : parsed) EXPECT_EQ(documented.count(key), 1u) << "not documented: " << key;
  for (const std::string& key : documented)
    EXPECT_EQ(parsed.count(key), 1u) << "documented, not parsed: " << key;
  EXPECT_GT(parsed.size(), 70u);  // sanity: the tables were found at all
}

}  // namespace
}  // namespace breakup::io
