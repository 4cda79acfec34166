#pragma once
// Numeric CSV tables with a header row: the one CSV reader of io/ (conditions, coefficient tables,
// atmospheres).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "io/errors.hpp"

namespace breakup::io {

/// A CSV file of numbers: named columns, one row per data line, each row remembering its file line.
struct CsvTable {
  std::string file;                         ///< as the user named it, for messages
  std::vector<std::string> columns;         ///< header names, trimmed
  std::vector<std::vector<double>> rows;    ///< rows[r][c], every row as wide as the header
  std::vector<int> lines;                   ///< 1-based file line of each row
  int header_line = 0;                      ///< 1-based file line of the header
  std::vector<int> header_positions;        ///< 1-based character column of each header name
  std::vector<std::vector<int>> positions;  ///< positions[r][c]: 1-based character column of the cell's text

  /// InputError at cell (row, column): "<file>:<line>:<character column>: <column name>: <message>".
  InputError cell_error(std::size_t row, std::size_t column, const std::string& message) const;
  /// InputError at header name `column`.
  InputError header_error(std::size_t column, const std::string& message) const;

  /// Index of a column, or -1.
  int find(const std::string& name) const;
  /// Index of a column that must exist (InputError naming the file and the column otherwise).
  int require(const std::string& name) const;
  /// InputError unless every column is one of `allowed`.
  void allow_only(const std::vector<std::string>& allowed) const;
};

/// Reads a numeric CSV (comma separated, '#' comment lines and blank lines skipped anywhere, a UTF-8 byte
/// order mark and CR line ends accepted, numbers as std::from_chars reads them with an optional leading '+').
/// Errors are InputError with file:line:column (the character column of the field's text) and the column
/// name: unreadable file, empty header, empty or duplicate column name, a missing value (empty field or too
/// few fields), more fields than the header, a field that is not a finite number, no data rows.
/// `check_header`, when given, sees the table right after its header is read (no rows yet), so that a header
/// a caller rejects is reported before any row problem.
CsvTable read_csv(const std::filesystem::path& path,
                  const std::function<void(const CsvTable&)>& check_header = {});

/// Writes `text` to `path` through a temporary file in the same directory, fsync and rename. Throws
/// std::filesystem::filesystem_error with the system's errno when the storage refuses (nothing at `path`
/// changes).
void write_text_file_atomically(const std::filesystem::path& path, const std::string& text);

/// Copies `from` to `to` (replaced), fsynced. Throws std::filesystem::filesystem_error with the system's
/// errno (std::filesystem::copy_file reports a full disk as an I/O error); a partial `to` is removed.
void copy_file_whole(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace breakup::io
