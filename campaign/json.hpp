#pragma once
// A minimal JSON emitter for the CLI's --json outputs (numbers printed round-trip exact).
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "engine/engine.hpp"

namespace breakup::campaign {

class JsonWriter {
 public:
  JsonWriter& begin_object() { return open('{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array() { return open('['); }
  JsonWriter& end_array() { return close(']'); }

  JsonWriter& key(std::string_view name) {
    separate();
    quote(name);
    text_ += ':';
    after_key_ = true;
    return *this;
  }
  JsonWriter& value(double number) {
    separate();
    if (!std::isfinite(number)) {
      text_ += "null";
    } else {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g", number);
      text_ += buffer;
    }
    return *this;
  }
  JsonWriter& value(std::string_view string) {
    separate();
    quote(string);
    return *this;
  }
  JsonWriter& value(const engine::Vec3& v) {
    begin_array();
    for (int i = 0; i < 3; ++i) value(v[i]);
    return end_array();
  }
  JsonWriter& value(const engine::Mat3& m) {
    begin_array();
    for (int r = 0; r < 3; ++r) {
      begin_array();
      for (int c = 0; c < 3; ++c) value(m(r, c));
      end_array();
    }
    return end_array();
  }
  template <typename T>
  JsonWriter& field(std::string_view name, const T& v) {
    key(name);
    return value(v);
  }
  const std::string& str() const { return text_; }

 private:
  JsonWriter& open(char bracket) {
    separate();
    text_ += bracket;
    first_ = true;
    return *this;
  }
  JsonWriter& close(char bracket) {
    text_ += bracket;
    first_ = false;
    return *this;
  }
  void separate() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_ && !text_.empty()) text_ += ',';
    first_ = false;
  }
  void quote(std::string_view s) {
    text_ += '"';
    for (char c : s) {
      if (c == '"' || c == '\\') {
        text_ += '\\';
        text_ += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        char buffer[8];
        std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
        text_ += buffer;
      } else {
        text_ += c;
      }
    }
    text_ += '"';
  }
  std::string text_;
  bool first_ = true;
  bool after_key_ = false;
};

}  // namespace breakup::campaign
