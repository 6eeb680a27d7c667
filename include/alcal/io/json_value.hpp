#pragma once
// JSON for the files alcal writes itself (the observability report, the HTML report's
// data): a small reader — values are null, booleans, numbers, strings, arrays and objects
// (keys in file order) — and the quoting of strings that the writers share.
#include <string>
#include <vector>

namespace alcal {

struct JsonValue {
  enum Kind { Null, Bool, Number, String, Array, Object } kind = Null;
  bool boolean = false;
  double number = 0;
  std::string text;
  std::vector<JsonValue> items;   // Array; an Object's values
  std::vector<std::string> keys;  // Object: the keys of `items`, in file order

  // The member `key` of an object, or nullptr.
  const JsonValue* find(const std::string& key) const;
  // Number, or `fallback` for null or a missing value.
  double number_or(double fallback) const { return kind == Number ? number : fallback; }
};

// Throws FileError naming `source` and the byte offset for malformed text.
JsonValue parse_json(const std::string& text, const std::string& source);

// `s` as a JSON string literal: quotes, backslashes and control characters escaped
// (RFC 8259), other bytes (UTF-8) as they are.
std::string json_quoted(const std::string& s);
// `v` as a JSON number that reads back to the same double (%.17g); null if not finite.
std::string json_number(double v);

}  // namespace alcal
