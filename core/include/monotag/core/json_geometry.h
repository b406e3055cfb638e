#pragma once
// JSON forms of poses used by every export: {"t_m":[x,y,z],"q_wxyz":[w,x,y,z]}.

#include <nlohmann/json_fwd.hpp>

#include "monotag/core/rigid3.h"

namespace monotag {

nlohmann::json PoseToJson(const Rigid3d& pose);
// Throws ConfigError naming `context` when fields are missing or malformed.
Rigid3d PoseFromJson(const nlohmann::json& json, const std::string& context);
Eigen::Vector3d Vector3FromJson(const nlohmann::json& json, const std::string& context);

}  // namespace monotag
