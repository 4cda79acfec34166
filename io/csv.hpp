#pragma once
// Numeric CSV tables with a header row: the one CSV reader of io/ (conditions, coefficient tables,
// atmospheres).
#include <filesystem>
#include <string>
#include <vector>

namespace breakup::io {

/// A CSV file of numbers: named columns, one row per data line, each row remembering its file line.
struct CsvTable {
  std::string file;                       ///< as the user named it, for messages
  std::vector<std::string> columns;       ///< header names, trimmed
  std::vector<std::vector<double>> rows;  ///< rows[r][c], every row as wide as the header
  std::vector<int> lines;                 ///< 1-based file line of each row

  /// Index of a column, or -1.
  int find(const std::string& name) const;
  /// Index of a column that must exist (InputError naming the file and the column otherwise).
  int require(const std::string& name) const;
  /// InputError unless every column is one of `allowed`.
  void allow_only(const std::vector<std::string>& allowed) const;
};

/// Reads a numeric CSV (comma separated, '#' comment lines and blank lines skipped). Errors are InputError
/// with file:line:column and the column name: unreadable file, empty header, duplicate column, wrong field
/// count, a field that is not a finite number, no data rows.
CsvTable read_csv(const std::filesystem::path& path);

/// Writes `text` to `path` through a temporary file in the same directory, fsync and rename.
void write_text_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace breakup::io
