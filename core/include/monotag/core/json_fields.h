#pragma once
// Reads the fields of one JSON object, remembering which were used; Finish() rejects the
// rest, so that a misspelt key is an error naming its path, never a silent default.

#include <nlohmann/json.hpp>
#include <set>
#include <string>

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
    try {
      *value = object_.at(key).get<T>();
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
  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> used_;
};

}  // namespace monotag
