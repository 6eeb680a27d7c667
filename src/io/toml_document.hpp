#pragma once
// Parsing a TOML document with errors in alcal's form (file:line:column: message).
#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "alcal/core/error.hpp"

namespace alcal {

inline toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source + ":" + std::to_string(e.source().begin.line) + ":" +
                      std::to_string(e.source().begin.column) + ": " +
                      std::string(e.description()));
  }
}

// Typed fields of a TOML table; errors name the file, line and field.
struct TomlReader {
  const std::string& source;
  std::string at(const toml::node& n) const {
    return source + ":" + std::to_string(n.source().begin.line) + ": ";
  }
  [[noreturn]] void fail(const toml::node& n, const std::string& msg) const {
    throw ConfigError(at(n) + msg);
  }

  template <class T>
  T integer(const toml::table& t, const char* key, T fallback, T min) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_integer()) fail(*n, std::string("field '") + key + "' must be an integer");
    const auto v = n->value<std::int64_t>().value();
    if (v < std::int64_t(min))
      fail(*n, std::string("field '") + key + "' = " + std::to_string(v) +
                   "; must be >= " + std::to_string(min));
    return T(v);
  }
  double number(const toml::table& t, const char* key, double fallback) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!(n->is_integer() || n->is_floating_point()))
      fail(*n, std::string("field '") + key + "' must be a number");
    // An integer too large for an exact double has no value<double>(): convert it here.
    const double v =
        n->is_integer() ? double(n->value<std::int64_t>().value()) : n->value<double>().value();
    if (!std::isfinite(v) || v < 0)
      fail(*n, std::string("field '") + key + "' must be finite and >= 0");
    return v;
  }
  std::string string(const toml::table& t, const char* key, const std::string& fallback) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_string()) fail(*n, std::string("field '") + key + "' must be a string");
    return n->value<std::string>().value();
  }
  std::vector<std::string> strings(const toml::table& t, const char* key) const {
    const toml::node* n = t.get(key);
    if (!n) throw ConfigError(source + ": missing field '" + key + "'");
    const toml::array* a = n->as_array();
    if (!a || a->empty())
      fail(*n, std::string("field '") + key + "' must be a non-empty array of strings");
    std::vector<std::string> out;
    for (const auto& e : *a) {
      if (!e.is_string()) fail(*n, std::string("field '") + key + "' must contain strings only");
      out.push_back(e.value<std::string>().value());
    }
    return out;
  }
};

}  // namespace alcal
