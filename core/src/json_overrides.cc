#include "monotag/core/json_overrides.h"

#include "monotag/core/errors.h"

namespace monotag {

void ApplyOverride(nlohmann::json* config, const std::string& assignment) {
  const size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0)
    throw ConfigError("--set '" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, equals);
  const std::string text = assignment.substr(equals + 1);
  nlohmann::json value;
  try {
    value = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    value = text;
  } catch (const nlohmann::json::out_of_range&) {
    throw ConfigError("--set '" + assignment + "': the value is out of range");
  }
  nlohmann::json* node = config;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw ConfigError("--set '" + assignment + "': empty path component");
    if (!node->is_object()) throw ConfigError("--set '" + assignment + "': '" + key.substr(0, start) + "' is not a section");
    if (dot == std::string::npos) {
      (*node)[part] = value;
      return;
    }
    node = &(*node)[part];
    if (node->is_null()) *node = nlohmann::json::object();
    start = dot + 1;
  }
}

void ApplyOverrides(nlohmann::json* config, const std::vector<std::string>& assignments) {
  for (const std::string& assignment : assignments) ApplyOverride(config, assignment);
}

}  // namespace monotag
