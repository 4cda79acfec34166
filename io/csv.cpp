#include "io/csv.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>

#include "io/errors.hpp"

namespace breakup::io {

namespace {

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return std::string(text.substr(first, last - first + 1));
}

struct Field {
  std::string text;
  int column;  // 1-based character column of the field's start
};

std::vector<Field> split(const std::string& line) {
  std::vector<Field> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string::npos ? line.size() : comma;
    fields.push_back({trim(std::string_view(line).substr(start, end - start)), static_cast<int>(start) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool is_skipped(const std::string& line) {
  const std::string content = trim(line);
  return content.empty() || content.front() == '#';
}

}  // namespace

int CsvTable::find(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

int CsvTable::require(const std::string& name) const {
  const int index = find(name);
  if (index < 0) throw InputError(file, 1, 0, name, "required column is missing");
  return index;
}

void CsvTable::allow_only(const std::vector<std::string>& allowed) const {
  for (const std::string& column : columns) {
    if (std::find(allowed.begin(), allowed.end(), column) == allowed.end()) {
      std::string list;
      for (const std::string& name : allowed) list += (list.empty() ? "" : ", ") + name;
      throw InputError(file, 1, 0, column, "unknown column; expected some of: " + list);
    }
  }
}

CsvTable read_csv(const std::filesystem::path& path) {
  CsvTable table;
  table.file = path.string();
  std::ifstream in(path);
  if (!in) throw InputError(table.file, 0, 0, "", std::string("cannot open: ") + std::strerror(errno));
  std::string line;
  int line_number = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (is_skipped(line)) continue;
    const std::vector<Field> fields = split(line);
    if (!have_header) {
      for (const Field& field : fields) {
        if (field.text.empty())
          throw InputError(table.file, line_number, field.column, "", "empty column name");
        if (table.find(field.text) >= 0) {
          throw InputError(table.file, line_number, field.column, field.text, "duplicate column");
        }
        table.columns.push_back(field.text);
      }
      have_header = true;
      continue;
    }
    if (fields.size() != table.columns.size()) {
      throw InputError(table.file, line_number, 0, "",
                       "expected " + std::to_string(table.columns.size()) + " fields, found " +
                           std::to_string(fields.size()));
    }
    std::vector<double> row(fields.size());
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string& text = fields[c].text;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), row[c]);
      if (text.empty() || error != std::errc() || end != text.data() + text.size() ||
          !std::isfinite(row[c])) {
        throw InputError(table.file, line_number, fields[c].column, table.columns[c],
                         "'" + text + "' is not a finite number");
      }
    }
    table.rows.push_back(std::move(row));
    table.lines.push_back(line_number);
  }
  if (!have_header) throw InputError(table.file, 0, 0, "", "empty file: expected a header row");
  if (table.rows.empty()) throw InputError(table.file, line_number, 0, "", "no data rows");
  return table;
}

void write_text_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path temporary =
      path.parent_path() / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()));
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0)
    throw InputError(path.string(), 0, 0, "", std::string("cannot create: ") + std::strerror(errno));
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0) {
      ::close(fd);
      std::filesystem::remove(temporary);
      throw InputError(path.string(), 0, 0, "", std::string("write failed: ") + std::strerror(errno));
    }
    written += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!synced || std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::filesystem::remove(temporary);
    throw InputError(path.string(), 0, 0, "", std::string("cannot finish writing: ") + std::strerror(errno));
  }
}

}  // namespace breakup::io
