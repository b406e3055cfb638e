#pragma once
// Creates marker detectors by name through an explicit registry: "aruco", "apriltag", or
// a path to an external plugin (.so, see detector_plugin_abi.h). No self-registering
// statics: static linking cannot silently drop a plugin.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/core/option_list.h"
#include "monotag/frontend/marker_detector.h"

namespace monotag {

// The configuration keys of a built-in detector (its section), with defaults and meanings.
std::vector<OptionInfo> DetectorOptionList(const std::string& name);

// `config` is the detector's own sub-config (unknown keys are ConfigErrors). Throws
// ConfigError for an unknown name or a plugin that cannot be loaded (missing file,
// missing entry symbol, wrong ABI version, refused config).
std::unique_ptr<MarkerDetector> CreateMarkerDetector(const std::string& name_or_path,
                                                     const nlohmann::json& config);

// True when `name_or_path` designates an external plugin file rather than a built-in.
bool IsExternalPluginPath(const std::string& name_or_path);

}  // namespace monotag
