#pragma once
// A small JSON reader for the files alcal writes itself (the observability report): values
// are null, booleans, numbers, strings, arrays and objects (keys in file order).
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

}  // namespace alcal
