#pragma once
// The error type of bad input: everything a user can get wrong in a file ends here, naming where.
#include <stdexcept>
#include <string>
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

}  // namespace breakup::io
