// Problem collection and the one-line-per-problem error text.
#include "teleop/core/validation.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

namespace teleop {

std::string format_double(double v) {
  char buf[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string Problem::to_string() const {
  if (value.empty()) return path + ": " + allowed;
  return path + " = " + value + ": " + allowed;
}

void Problems::add(std::string path, std::string value, std::string allowed) {
  list_.push_back({std::move(path), std::move(value), std::move(allowed)});
}

void Problems::add(std::string path, double value, std::string allowed) {
  add(std::move(path), format_double(value), std::move(allowed));
}

void Problems::require_open(const std::string& path, double value, double lo, double hi) {
  if (!(value > lo && value < hi)) {
    add(path, value, "must be in (" + format_double(lo) + ", " + format_double(hi) + ")");
  }
}

void Problems::require_positive(const std::string& path, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) add(path, value, "must be > 0 and finite");
}

void Problems::require_at_least(const std::string& path, double value, double lo) {
  if (!(value >= lo) || !std::isfinite(value)) {
    add(path, value, "must be >= " + format_double(lo) + " and finite");
  }
}

void Problems::merge(const Problems& other, const std::string& prefix) {
  for (const Problem& p : other.list_) {
    list_.push_back({prefix.empty() ? p.path : prefix + "." + p.path, p.value, p.allowed});
  }
}

void Problems::throw_if_any(const std::string& source) const {
  if (!list_.empty()) throw ConfigError(source, list_);
}

namespace {
std::string join(const std::string& source, const std::vector<Problem>& problems) {
  std::string out;
  for (const Problem& p : problems) {
    if (!out.empty()) out += '\n';
    out += source.empty() ? p.to_string() : source + ": " + p.to_string();
  }
  return out;
}
}  // namespace

ConfigError::ConfigError(const std::string& source, std::vector<Problem> problems)
    : std::runtime_error(join(source, problems)), problems_(std::move(problems)) {}

ConfigError::ConfigError(const std::string& message) : std::runtime_error(message) {}

bool is_ipv4_address(const std::string& text) {
  unsigned a, b, c, d;
  char tail;
  return std::sscanf(text.c_str(), "%u.%u.%u.%u%c", &a, &b, &c, &d, &tail) == 4 && a <= 255 &&
         b <= 255 && c <= 255 && d <= 255;
}

}  // namespace teleop
