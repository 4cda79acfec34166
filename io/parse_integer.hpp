#pragma once
// The one integer parser of command-line values, journal fields and environment settings.
#include <charconv>
#include <concepts>
#include <optional>
#include <string_view>
#include <system_error>

namespace breakup::io {

/// A whole number >= 0 written in decimal digits that make up all of `text`: nullopt when `text` is empty,
/// carries a sign ('+' or '-'), spaces or any other character, or exceeds T's range.
template <std::integral T>
std::optional<T> parse_whole_number(std::string_view text) {
  if (text.empty() || text.front() < '0' || text.front() > '9') return std::nullopt;
  T value{};
  const char* const end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc{} || stop != end) return std::nullopt;
  return value;
}

}  // namespace breakup::io
