#pragma once
// Options that describe themselves. Each options struct declares its configuration fields
// once, in a `DeclareFields(visitor, options)` function beside it:
//
//   template <typename V>
//   void DeclareFields(V& v, AdmissionOptions& o) {
//     v.Field("min_side_px", o.min_side_px, AtLeast(0), "px", "shortest marker side admitted");
//   }
//
// and every use of the list is a visitor: reading a JSON section (unknown keys refused),
// writing it (effective_config.json), checking ranges (IsValid, naming the field and the
// value) and listing keys with default, unit, range and meaning (`monotag config --list`).
// The defaults are the struct's own initial values.

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "monotag/core/json_fields.h"

namespace monotag {

// The allowed values of a numeric field: an interval, each end open or closed.
struct OptionRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  bool Contains(double value) const {
    if (!(value == value)) return false;  // NaN is never allowed
    const bool above = min_open ? value > min : value >= min;
    const bool below = max_open ? value < max : value <= max;
    return above && below;
  }
  std::string Text() const {
    const bool low = std::isfinite(min), high = std::isfinite(max);
    std::ostringstream text;
    if (!low && !high) return "any";
    if (low && !high) {
      if (min == 0 && min_open) return "positive";
      text << (min_open ? "> " : ">= ") << min;
    } else if (!low) {
      text << (max_open ? "< " : "<= ") << max;
    } else {
      text << "in " << (min_open ? "(" : "[") << min << ", " << max << (max_open ? ")" : "]");
    }
    return text.str();
  }
};

inline OptionRange AnyValue() { return {}; }
inline OptionRange AtLeast(double min) { return {min, std::numeric_limits<double>::infinity(), false, false}; }
inline OptionRange Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
inline OptionRange Between(double min, double max) { return {min, max, false, false}; }
inline OptionRange AboveUpTo(double min, double max) { return {min, max, true, false}; }  // (min, max]

// One row of `monotag config --list`.
struct OptionInfo {
  std::string key;  // section.name
  nlohmann::json default_value;
  std::string unit;
  std::string range;
  std::string meaning;
};

// Reads a JSON section into the fields; keys absent keep their values, unknown keys throw.
class OptionReader {
 public:
  OptionReader(const nlohmann::json& section, const std::string& name) : fields_(section, name) {}
  template <typename T>
  void Field(const char* key, T& value, const OptionRange& = {}, const char* = "", const char* = "") {
    fields_.Get(key, &value);
  }
  void Finish() const { fields_.Finish(); }

 private:
  JsonFields fields_;
};

// Writes the fields as a JSON object.
class OptionWriter {
 public:
  template <typename T>
  void Field(const char* key, T& value, const OptionRange& = {}, const char* = "", const char* = "") {
    json_[key] = value;
  }
  const nlohmann::json& json() const { return json_; }

 private:
  nlohmann::json json_ = nlohmann::json::object();
};

// Checks every numeric field against its range; the first failure is kept as a message
// naming the field, the value and the allowed range.
class OptionChecker {
 public:
  explicit OptionChecker(std::string section) : section_(std::move(section)) {}
  template <typename T>
  void Field(const char* key, T& value, const OptionRange& range = {}, const char* = "", const char* = "") {
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      if (!error_.empty() || range.Contains(static_cast<double>(value))) return;
      std::ostringstream message;
      message << section_ << "." << key << " must be " << range.Text() << ", got " << value;
      error_ = message.str();
    }
  }
  const std::string& error() const { return error_; }

 private:
  std::string section_;
  std::string error_;
};

// Collects the rows of `monotag config --list`.
class OptionLister {
 public:
  explicit OptionLister(std::string section) : section_(std::move(section)) {}
  template <typename T>
  void Field(const char* key, T& value, const OptionRange& range = {}, const char* unit = "",
             const char* meaning = "") {
    const bool numeric = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;
    rows_.push_back({section_ + "." + key, nlohmann::json(value), unit, numeric ? range.Text() : "", meaning});
  }
  const std::vector<OptionInfo>& rows() const { return rows_; }

 private:
  std::string section_;
  std::vector<OptionInfo> rows_;
};

// The uses of a declared options struct, by section name (`tracker`, `metric`, ...).
template <typename Options>
void ReadOptions(const nlohmann::json& section, const std::string& name, Options* options) {
  OptionReader reader(section, name);
  DeclareFields(reader, *options);
  reader.Finish();
}

template <typename Options>
nlohmann::json OptionsToJson(Options options) {  // a copy: the visitors take fields by reference
  OptionWriter writer;
  DeclareFields(writer, options);
  return writer.json();
}

// As Ceres' Solver::Options::IsValid: false with `error` naming the field and its value.
template <typename Options>
bool OptionsAreValid(Options options, const std::string& name, std::string* error) {
  OptionChecker checker(name);
  DeclareFields(checker, options);
  if (error) *error = checker.error();
  return checker.error().empty();
}

template <typename Options>
std::vector<OptionInfo> ListOptions(Options options, const std::string& name) {
  OptionLister lister(name);
  DeclareFields(lister, options);
  return lister.rows();
}

}  // namespace monotag
