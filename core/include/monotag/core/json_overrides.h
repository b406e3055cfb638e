#pragma once
// `--set key=value` overrides: dotted paths into a JSON config (`aruco.corner_refinement=none`,
// `tracker.loop_closure=false`). The value is parsed as JSON when it is valid JSON (numbers,
// booleans, arrays, quoted strings), otherwise taken as a plain string.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace monotag {

// Throws ConfigError for a malformed override or a path through a non-object value.
// Whether the key exists is for the consumer to check (unknown keys are errors there).
void ApplyOverride(nlohmann::json* config, const std::string& assignment);
void ApplyOverrides(nlohmann::json* config, const std::vector<std::string>& assignments);

}  // namespace monotag
