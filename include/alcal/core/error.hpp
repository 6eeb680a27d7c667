#pragma once
// Library error types. The library never prints; it throws these with a message
// that names the file, line, field or option at fault.
#include <stdexcept>
#include <string>
#include <utility>

namespace alcal {

// A bad option value or a bad description (robot file field, preset, selector options).
struct ConfigError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// A ConfigError about one field of a settings struct, which it names as data: what() is
// field() + detail() ("batch" + " = 0; must be >= 1"). The I/O layer's settings table maps
// the field to the flag or grid key that set it (io/settings_table.hpp).
class FieldError : public ConfigError {
 public:
  FieldError(const std::string& field, const std::string& detail)
      : ConfigError(field + detail), field_(field), detail_(detail) {}
  const std::string& field() const noexcept { return field_; }
  const std::string& detail() const noexcept { return detail_; }

 private:
  std::string field_, detail_;
};

// Runs check(); a FieldError it throws names its field as a member of `owner`
// ("design" and "ridge" give "design.ridge"), so nested settings name their full path.
template <class Check>
void validate_member(const std::string& owner, Check&& check) {
  try {
    std::forward<Check>(check)();
  } catch (const FieldError& e) {
    throw FieldError(owner + "." + e.field(), e.detail());
  }
}

// A file that cannot be read or written, or whose contents are malformed.
struct FileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace alcal

// Internal consistency checks in hot loops; compiled out in Release.
#ifdef NDEBUG
#define ALCAL_ASSERT(cond) ((void)0)
#else
#include <cassert>
#define ALCAL_ASSERT(cond) assert(cond)
#endif
