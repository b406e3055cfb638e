#include "monotag/plugins/detector_registry.h"

#include "builtin_detectors.h"
#include "monotag/core/errors.h"

namespace monotag {

std::vector<OptionInfo> DetectorOptionList(const std::string& name) {
  if (name == "aruco") return ArucoOptionList();
  if (name == "apriltag") return AprilTagOptionList();
  throw ConfigError("no option list for detector '" + name + "' (built-in detectors: aruco, apriltag)");
}

bool IsExternalPluginPath(const std::string& name_or_path) {
  return name_or_path.find('/') != std::string::npos ||
         (name_or_path.size() > 3 && name_or_path.compare(name_or_path.size() - 3, 3, ".so") == 0);
}

std::unique_ptr<MarkerDetector> CreateMarkerDetector(const std::string& name_or_path, const nlohmann::json& config) {
  if (name_or_path == "aruco") return CreateArucoDetector(config);
  if (name_or_path == "apriltag") return CreateAprilTagDetector(config);
  if (IsExternalPluginPath(name_or_path)) return LoadExternalDetector(name_or_path, config);
  throw ConfigError("unknown detector '" + name_or_path + "' (aruco, apriltag, or a path to a plugin .so)");
}

}  // namespace monotag
