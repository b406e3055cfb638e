#pragma once
// Factories of the built-in detector plugins (each in its own .cc with its library's
// headers kept private there).

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "monotag/core/option_list.h"
#include "monotag/frontend/marker_detector.h"

namespace monotag {

std::unique_ptr<MarkerDetector> CreateArucoDetector(const nlohmann::json& config);
std::unique_ptr<MarkerDetector> CreateAprilTagDetector(const nlohmann::json& config);
std::vector<OptionInfo> ArucoOptionList();
std::vector<OptionInfo> AprilTagOptionList();
std::unique_ptr<MarkerDetector> LoadExternalDetector(const std::string& path, const nlohmann::json& config);

}  // namespace monotag
