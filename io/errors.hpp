#pragma once
// The error type of bad input: everything a user can get wrong in a file ends here, naming where.
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace breakup::io {

/// Bad input (a malformed, inconsistent or unreadable file). The CLI prints what() and exits with code 2.
/// what() = "<file>:<line>:<column>: <key>: <message>"; line and column are left out when 0, the key
/// when empty.
struct InputError : std::runtime_error {
  InputError(std::string file_, int line_, int column_, std::string key_, std::string message_)
      : std::runtime_error(format(file_, line_, column_, key_, message_)),
        file(std::move(file_)),
        key(std::move(key_)),
        message(std::move(message_)),
        line(line_),
        column(column_) {}

  std::string file;     ///< the file as the user named it
  std::string key;      ///< full key path, e.g. "component[0].shape.radius_m"; empty for file-level errors
  std::string message;  ///< what is wrong, without the location
  int line = 0;         ///< 1-based; 0 when unknown
  int column = 0;       ///< 1-based; 0 when unknown

 private:
  static std::string format(const std::string& file, int line, int column, const std::string& key,
                            const std::string& message) {
    std::string text = file;
    if (line > 0) {
      text += ':' + std::to_string(line);
      if (column > 0) text += ':' + std::to_string(column);
    }
    text += ": ";
    if (!key.empty()) text += key + ": ";
    return text + message;
  }
};

/// Which storage failure the text of an error (an HDF5 or file-system reason) names: a full disk, a quota, an
/// I/O error, a file-size limit or a read-only file system ("No space left on device", ...); empty when none.
inline std::string storage_reason(std::string_view text) {
  for (const char* reason : {"No space left on device", "Disk quota exceeded", "Input/output error",
                             "File too large", "Read-only file system"})
    if (text.find(reason) != std::string_view::npos) return reason;
  return {};
}

/// The text of an error says the storage failed (storage_reason is not empty).
inline bool is_storage_failure(std::string_view text) {
  return !storage_reason(text).empty();
}

}  // namespace breakup::io
