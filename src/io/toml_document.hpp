#pragma once
// Parsing a TOML document with errors in alcal's form (file:line:column: message).
#include <string>

#include <toml++/toml.h>

#include "alcal/core/error.hpp"

namespace alcal {

inline toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source + ":" + std::to_string(e.source().begin.line) + ":" +
                      std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
  }
}

}  // namespace alcal
