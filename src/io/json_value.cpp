#include "alcal/io/json_value.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "alcal/core/error.hpp"
#include "alcal/io/exact_number.hpp"

namespace alcal {

const JsonValue* JsonValue::find(const std::string& key) const {
  for (std::size_t i = 0; i < keys.size(); ++i)
    if (keys[i] == key) return &items[i];
  return nullptr;
}

namespace {

struct Parser {
  const std::string& s;
  const std::string& source;
  std::size_t i = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw FileError(source + ": byte " + std::to_string(i) + ": " + what);
  }
  void space() {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  }
  bool take(const char* word) {
    const std::string w(word);
    if (s.compare(i, w.size(), w) != 0) return false;
    i += w.size();
    return true;
  }
  // The 4 hex digits after the 'u' at i, leaving i on the last of them.
  unsigned hex4() {
    if (i + 4 >= s.size()) fail("unterminated \\u escape");
    unsigned v = 0;
    for (int k = 1; k <= 4; ++k) {
      const char h = s[i + std::size_t(k)];
      if (!std::isxdigit(static_cast<unsigned char>(h))) fail("bad \\u escape");
      v = v * 16 +
          unsigned(std::isdigit(static_cast<unsigned char>(h)) ? h - '0' : (h | 0x20) - 'a' + 10);
    }
    i += 4;
    return v;
  }
  // \uXXXX (i on the 'u') as UTF-8: a surrogate pair as its one code point, a lone half
  // is an error. Leaves i on the last hex digit.
  std::string code_point() {
    unsigned v = hex4();
    if (v >= 0xDC00 && v <= 0xDFFF) fail("\\u escape: a low surrogate without a high one");
    if (v >= 0xD800 && v <= 0xDBFF) {
      if (s.compare(i + 1, 2, "\\u") != 0) fail("\\u escape: a high surrogate without a low one");
      i += 2;
      const unsigned low = hex4();
      if (low < 0xDC00 || low > 0xDFFF) fail("\\u escape: a high surrogate without a low one");
      v = 0x10000 + ((v - 0xD800) << 10) + (low - 0xDC00);
    }
    std::string out;
    if (v < 0x80) {
      out += char(v);
    } else if (v < 0x800) {
      out += char(0xC0 | (v >> 6));
      out += char(0x80 | (v & 0x3F));
    } else if (v < 0x10000) {
      out += char(0xE0 | (v >> 12));
      out += char(0x80 | ((v >> 6) & 0x3F));
      out += char(0x80 | (v & 0x3F));
    } else {
      out += char(0xF0 | (v >> 18));
      out += char(0x80 | ((v >> 12) & 0x3F));
      out += char(0x80 | ((v >> 6) & 0x3F));
      out += char(0x80 | (v & 0x3F));
    }
    return out;
  }
  std::string string() {
    if (s[i] != '"') fail("expected a string");
    ++i;
    std::string out;
    while (i < s.size() && s[i] != '"') {
      if (s[i] == '\\' && i + 1 < s.size()) {
        const char e = s[++i];
        if (e == 'u')
          out += code_point();
        else
          out += e == 'n'   ? '\n'
                 : e == 't' ? '\t'
                 : e == 'r' ? '\r'
                 : e == 'b' ? '\b'
                 : e == 'f' ? '\f'
                            : e;
      } else {
        out += s[i];
      }
      ++i;
    }
    if (i >= s.size()) fail("unterminated string");
    ++i;
    return out;
  }
  JsonValue value(int depth) {
    if (depth > 64) fail("nested too deeply");
    space();
    if (i >= s.size()) fail("unexpected end");
    JsonValue v;
    const char c = s[i];
    if (c == '{') {
      v.kind = JsonValue::Object;
      ++i;
      space();
      if (i < s.size() && s[i] == '}') {
        ++i;
        return v;
      }
      while (true) {
        space();
        std::string key = string();
        space();
        if (i >= s.size() || s[i] != ':') fail("expected ':'");
        ++i;
        v.keys.push_back(std::move(key));
        v.items.push_back(value(depth + 1));
        space();
        if (i < s.size() && s[i] == ',') {
          ++i;
          continue;
        }
        if (i < s.size() && s[i] == '}') {
          ++i;
          return v;
        }
        fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      v.kind = JsonValue::Array;
      ++i;
      space();
      if (i < s.size() && s[i] == ']') {
        ++i;
        return v;
      }
      while (true) {
        v.items.push_back(value(depth + 1));
        space();
        if (i < s.size() && s[i] == ',') {
          ++i;
          continue;
        }
        if (i < s.size() && s[i] == ']') {
          ++i;
          return v;
        }
        fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      v.kind = JsonValue::String;
      v.text = string();
      return v;
    }
    if (take("true") || take("false")) {
      v.kind = JsonValue::Bool;
      v.boolean = s[i - 1] == 'e' && s.compare(i - 4, 4, "true") == 0;
      return v;
    }
    if (take("null")) return v;
    char* end = nullptr;
    v.number = std::strtod(s.c_str() + i, &end);
    if (end == s.c_str() + i) fail("expected a value");
    v.kind = JsonValue::Number;
    i = std::size_t(end - s.c_str());
    return v;
  }
};

}  // namespace

std::string json_quoted(const std::string& s) {
  static const char* const hex = "0123456789abcdef";
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20) {
      out += "\\u00";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_number(double v) { return std::isfinite(v) ? exact_number(v) : "null"; }

JsonValue parse_json(const std::string& text, const std::string& source) {
  Parser p{text, source};
  JsonValue v = p.value(0);
  p.space();
  if (p.i != text.size()) p.fail("text after the value");
  return v;
}

}  // namespace alcal
