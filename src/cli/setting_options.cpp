#include "setting_options.hpp"

#include <limits>
#include <type_traits>

namespace alcal::cli {

namespace {

template <class T>
void add_check(CLI::Option* opt, const SettingCheck& c) {
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    switch (c.kind) {
      case SettingCheck::Kind::None:
        break;
      case SettingCheck::Kind::AtLeast:
        if (c.lo == 0)
          opt->check(CLI::NonNegativeNumber);
        else
          opt->check(CLI::Range(T(c.lo), std::numeric_limits<T>::max()));
        break;
      case SettingCheck::Kind::Positive:
        opt->check(CLI::PositiveNumber);
        break;
      case SettingCheck::Kind::Range:
        opt->check(CLI::Range(T(c.lo), T(c.hi)));
        break;
    }
  }
}

}  // namespace

SettingOptions::SettingOptions(CLI::App* app,
                               const std::map<std::string, std::function<void()>>& before,
                               const std::set<std::string>& only) {
  const RunSettings defaults;
  for (const SettingRow& row : settings_table()) {
    if (!*row.flag || (!only.empty() && !only.count(row.flag))) continue;
    if (auto hook = before.find(row.flag); hook != before.end()) hook->second();
    CLI::Option* opt = std::visit(
        [&](const auto& a) {
          using T = std::decay_t<decltype(a.get(defaults))>;
          T& value = std::get<T>(values_.emplace_back(a.get(defaults)));
          CLI::Option* o = nullptr;
          if constexpr (std::is_same_v<T, bool>) {
            o = app->add_flag(row.flag, value, row.help);
          } else {
            o = app->add_option(row.flag, value, row.help);
            if constexpr (std::is_same_v<T, std::vector<long>>) o->delimiter(',');
            add_check<T>(o, row.cli);
            if (row.show_default) o->capture_default_str();
          }
          return o;
        },
        row.access);
    options_.emplace_back(&row, opt);
  }
}

RunSettings SettingOptions::settings() const {
  RunSettings s;
  for (std::size_t i = 0; i < options_.size(); ++i) {
    const auto& [row, opt] = options_[i];
    if (opt->count() == 0) continue;
    std::visit(
        [&, row = row](const auto& a) {
          using T = std::decay_t<decltype(a.get(s))>;
          try {
            a.set(s, std::get<T>(values_[i]));
          } catch (const ConfigError& e) {
            throw ConfigError(std::string(row->flag) + ": " + e.what());
          }
        },
        row->access);
  }
  return s;
}

CLI::Option* SettingOptions::option(const std::string& flag) const {
  for (const auto& [row, opt] : options_)
    if (flag == row->flag) return opt;
  throw std::logic_error("no setting option " + flag);
}

namespace {

template <class Check>
void naming_flags(Check&& check) {
  try {
    check();
  } catch (const FieldError& e) {
    const SettingRow* row = setting_by_field(e.field());
    if (!row || !*row->flag) throw;
    throw ConfigError(row->flag + e.detail());
  }
}

}  // namespace

void validate_naming_flags(const CalibrationConfig& c) {
  naming_flags([&] { validate(c); });
}

void validate_selection_naming_flags(const CalibrationConfig& c) {
  naming_flags([&] { validate_selection(c); });
}

}  // namespace alcal::cli
