// Writing the project's JSON files (metrics.json, side.json, bounds.json): one number format
// (%.10g, `null` for NaN and infinities, which JSON has not) and an object builder that keeps the
// keys in the order they are added, so the same figures give the same bytes.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

namespace teleop::json {

/// A number as JSON: %.10g, or null when not finite.
inline std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

/// A string as JSON (quotes, backslashes and control characters escaped).
inline std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += b;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// {"key": value, ...} in insertion order. `multiline` puts one key per line (top-level files).
class Object {
 public:
  explicit Object(bool multiline = false) : multiline_(multiline) {}
  Object& raw(const std::string& key, const std::string& json) {
    body_ += (body_.empty() ? "" : multiline_ ? ",\n" : ", ");
    body_ += (multiline_ ? "  " : "") + quoted(key) + ": " + json;
    return *this;
  }
  Object& num(const std::string& key, double v) { return raw(key, number(v)); }
  Object& integer(const std::string& key, std::int64_t v) { return raw(key, std::to_string(v)); }
  Object& uinteger(const std::string& key, std::uint64_t v) { return raw(key, std::to_string(v)); }
  Object& str(const std::string& key, const std::string& v) { return raw(key, quoted(v)); }
  Object& boolean(const std::string& key, bool v) { return raw(key, v ? "true" : "false"); }
  Object& object(const std::string& key, const Object& o) { return raw(key, o.text()); }
  std::string text() const {
    return multiline_ ? "{\n" + body_ + "\n}\n" : "{" + body_ + "}";
  }

 private:
  bool multiline_;
  std::string body_;
};

}  // namespace teleop::json
