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
  int column;  // 1-based character column of the field's text (after leading blanks)
};

std::vector<Field> split(std::string_view line) {
  std::vector<Field> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string::npos ? line.size() : comma;
    const std::string_view raw = line.substr(start, end - start);
    const std::size_t lead = std::min(raw.find_first_not_of(" \t"), raw.size());
    fields.push_back({trim(raw), static_cast<int>(start + lead) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool is_skipped(std::string_view line) {
  const std::string content = trim(line);
  return content.empty() || content.front() == '#';
}

}  // namespace

InputError CsvTable::cell_error(std::size_t row, std::size_t column, const std::string& message) const {
  return InputError(file, lines[row], positions[row][column], columns[column], message);
}

InputError CsvTable::header_error(std::size_t column, const std::string& message) const {
  return InputError(file, header_line, header_positions[column], columns[column], message);
}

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

CsvTable read_csv(const std::filesystem::path& path,
                  const std::function<void(const CsvTable&)>& check_header) {
  CsvTable table;
  table.file = path.string();
  std::ifstream in(path);
  if (!in) throw InputError(table.file, 0, 0, "", std::string("cannot open: ") + std::strerror(errno));
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::string_view text = line;
    if (line_number == 1 && text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 byte order mark
    if (text.ends_with('\r')) text.remove_suffix(1);
    if (is_skipped(text)) continue;
    const std::vector<Field> fields = split(text);
    if (table.header_line == 0) {
      table.header_line = line_number;
      for (const Field& field : fields) {
        if (field.text.empty())
          throw InputError(table.file, line_number, field.column, "", "empty column name");
        if (table.find(field.text) >= 0) {
          throw InputError(table.file, line_number, field.column, field.text, "duplicate column");
        }
        table.columns.push_back(field.text);
        table.header_positions.push_back(field.column);
      }
      if (check_header) check_header(table);
      continue;
    }
    if (fields.size() > table.columns.size()) {
      throw InputError(table.file, line_number, fields[table.columns.size()].column, "",
                       "more values than the " + std::to_string(table.columns.size()) +
                           " columns of the header (line " + std::to_string(table.header_line) + ")");
    }
    if (fields.size() < table.columns.size()) {
      throw InputError(table.file, line_number, static_cast<int>(text.size()) + 1,
                       table.columns[fields.size()], "missing value");
    }
    std::vector<double> row(fields.size());
    std::vector<int> positions(fields.size());
    for (std::size_t c = 0; c < fields.size(); ++c) {
      std::string_view number = fields[c].text;
      positions[c] = fields[c].column;
      if (number.empty())
        throw InputError(table.file, line_number, fields[c].column, table.columns[c], "missing value");
      if (number.front() == '+') number.remove_prefix(1);
      const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(), row[c]);
      if (error != std::errc() || end != number.data() + number.size() || !std::isfinite(row[c])) {
        throw InputError(table.file, line_number, fields[c].column, table.columns[c],
                         "'" + fields[c].text + "' is not a finite number");
      }
    }
    table.rows.push_back(std::move(row));
    table.positions.push_back(std::move(positions));
    table.lines.push_back(line_number);
  }
  if (in.bad())
    throw InputError(table.file, line_number, 0, "", std::string("read error: ") + std::strerror(errno));
  if (table.header_line == 0) throw InputError(table.file, 0, 0, "", "empty file: expected a header row");
  if (table.rows.empty()) throw InputError(table.file, line_number, 0, "", "no data rows");
  return table;
}

void write_text_file_atomically(const std::filesystem::path& path, const std::string& text) {
  // A failure is the storage's, not the input's: a filesystem_error with the system's errno (callers map a
  // full disk to exit 4).
  const auto refused = [&](const char* what, int code) {
    return std::filesystem::filesystem_error(what, path, std::error_code(code, std::generic_category()));
  };
  const std::filesystem::path temporary =
      path.parent_path() / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()));
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw refused("cannot create", errno);
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0) {
      const int code = errno;
      ::close(fd);
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw refused("write failed", code);
    }
    written += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_code = errno;
  ::close(fd);
  if (!synced || std::rename(temporary.c_str(), path.c_str()) != 0) {
    const int code = synced ? errno : sync_code;
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw refused("cannot finish writing", code);
  }
}

void copy_file_whole(const std::filesystem::path& from, const std::filesystem::path& to) {
  const auto refused = [](const char* what, const std::filesystem::path& path, int code) {
    return std::filesystem::filesystem_error(what, path, std::error_code(code, std::generic_category()));
  };
  const int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) throw refused("cannot open", from, errno);
  const int out = ::open(to.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) {
    const int code = errno;
    ::close(in);
    throw refused("cannot create", to, code);
  }
  const auto fail = [&](const char* what, const std::filesystem::path& path, int code) {
    ::close(in);
    ::close(out);
    std::error_code ignored;
    std::filesystem::remove(to, ignored);
    return refused(what, path, code);
  };
  std::vector<char> buffer(std::size_t{1} << 20);
  for (;;) {
    const ssize_t got = ::read(in, buffer.data(), buffer.size());
    if (got < 0) throw fail("read failed", from, errno);
    if (got == 0) break;
    for (ssize_t done = 0; done < got;) {
      const ssize_t n = ::write(out, buffer.data() + done, static_cast<std::size_t>(got - done));
      if (n < 0) throw fail("write failed", to, errno);
      done += n;
    }
  }
  if (::fsync(out) != 0) throw fail("cannot finish writing", to, errno);
  ::close(in);
  if (::close(out) != 0) {
    const int code = errno;
    std::error_code ignored;
    std::filesystem::remove(to, ignored);
    throw refused("cannot finish writing", to, code);
  }
}

}  // namespace breakup::io
