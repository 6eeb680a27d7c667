#include "alcal/io/json_value.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"

using namespace alcal;

TEST_CASE("quoted strings are valid JSON and read back to the same bytes") {
  // Every ASCII byte (control characters, quote, backslash) and a few UTF-8 sequences.
  std::string all;
  for (int c = 1; c < 128; ++c) all += char(c);
  all += "\xc2\xb0 \xe2\x82\xac joint_1";
  const std::string q = json_quoted(all);
  CHECK(q.front() == '"');
  CHECK(q.back() == '"');
  // RFC 8259: no raw control character inside a string.
  for (const char c : q) CHECK(static_cast<unsigned char>(c) >= 0x20);
  const JsonValue v = parse_json("{\"name\": " + q + "}", "t.json");
  REQUIRE(v.find("name") != nullptr);
  CHECK(v.find("name")->text == all);
  CHECK(json_quoted("a\"b") == R"("a\"b")");
  CHECK(json_quoted("tab\there") == R"("tab\there")");
  CHECK(json_quoted(std::string(1, '\x01')) == R"("\u0001")");
}

TEST_CASE("\\u escapes read as UTF-8, and a broken one is an error at its byte") {
  CHECK(parse_json(R"("\u00b0\u20ac\u0041")", "t.json").text ==
        "\xc2\xb0\xe2\x82\xac"
        "A");
  // A surrogate pair is one code point (U+1F600, 4 bytes); a lone half is an error.
  CHECK(parse_json(R"("\ud83d\ude00")", "t.json").text == "\xf0\x9f\x98\x80");
  CHECK_THROWS_WITH_AS(parse_json(R"("\ud83d x")", "t.json"), doctest::Contains("surrogate"),
                       FileError);
  CHECK_THROWS_WITH_AS(parse_json(R"("\ude00")", "t.json"), doctest::Contains("surrogate"),
                       FileError);
  CHECK_THROWS_WITH_AS(parse_json(R"("\u00g0")", "t.json"), doctest::Contains("t.json: byte"),
                       FileError);
  CHECK_THROWS_WITH_AS(parse_json(R"("\u00)", "t.json"), doctest::Contains("t.json: byte"),
                       FileError);
}

TEST_CASE("numbers read back to the same double, and non-finite ones are null") {
  Rng rng(11);
  for (int k = 0; k < 1000; ++k) {
    const double x = rng.normal() * std::pow(10.0, double(int(rng.uniform() * 40) - 20));
    const JsonValue v = parse_json(json_number(x), "t.json");
    REQUIRE(v.kind == JsonValue::Number);
    CHECK(std::memcmp(&v.number, &x, sizeof x) == 0);
  }
  CHECK(json_number(std::numeric_limits<double>::quiet_NaN()) == "null");
  CHECK(json_number(-std::numeric_limits<double>::infinity()) == "null");
  CHECK(parse_json(json_number(std::numeric_limits<double>::infinity()), "t.json").kind ==
        JsonValue::Null);
}
