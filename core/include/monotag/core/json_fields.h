#pragma once
// Reads the fields of one JSON object, remembering which were used; Finish() rejects the
// rest, so that a misspelt key is an error naming its path, never a silent default.

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>

#include "monotag/core/errors.h"

namespace monotag {

class JsonFields {
 public:
  JsonFields(const nlohmann::json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) throw ConfigError(path_ + ": expected an object");
  }

  // Leaves *value unchanged when the key is absent.
  template <typename T>
  void Get(const char* key, T* value) {
    used_.insert(key);
    if (!object_.contains(key)) return;
    const nlohmann::json& item = object_.at(key);
    if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) CheckInteger<T>(key, item);
    try {
      *value = item.get<T>();
    } catch (const nlohmann::json::exception& error) {
      throw ConfigError(Path(key) + ": " + error.what());
    }
  }

  const nlohmann::json* Child(const char* key) {
    used_.insert(key);
    return object_.contains(key) ? &object_.at(key) : nullptr;
  }

  std::string Path(const std::string& key) const { return path_ + "." + key; }

  void Finish() const {
    for (const auto& item : object_.items()) {
      if (!used_.count(item.key())) throw ConfigError(path_ + ": unknown key '" + item.key() + "'");
    }
  }

 private:
  // nlohmann converts 2.5 to 2 and 1e20 to whatever the cast gives: an integer key takes
  // whole numbers in its type's range only.
  template <typename T>
  void CheckInteger(const char* key, const nlohmann::json& item) const {
    if (!item.is_number()) return;  // get<T>() names the type error
    const double number = item.get<double>();
    if (item.is_number_float() && number != std::floor(number))
      throw ConfigError(Path(key) + " must be a whole number, got " + item.dump());
    if (number < static_cast<double>(std::numeric_limits<T>::min()) ||
        number > static_cast<double>(std::numeric_limits<T>::max()))
      throw ConfigError(Path(key) + " is out of range: " + item.dump());
  }

  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> used_;
};

}  // namespace monotag
