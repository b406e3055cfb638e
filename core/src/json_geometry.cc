#include "monotag/core/json_geometry.h"

#include <nlohmann/json.hpp>

#include "monotag/core/errors.h"

namespace monotag {

nlohmann::json PoseToJson(const Rigid3d& pose) {
  Eigen::Quaterniond q = pose.rotation.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return {{"t_m", {pose.translation.x(), pose.translation.y(), pose.translation.z()}},
          {"q_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

Eigen::Vector3d Vector3FromJson(const nlohmann::json& json, const std::string& context) {
  if (!json.is_array() || json.size() != 3)
    throw ConfigError(context + ": expected an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!json[i].is_number()) throw ConfigError(context + ": expected numbers");
    v[i] = json[i].get<double>();
  }
  return v;
}

Rigid3d PoseFromJson(const nlohmann::json& json, const std::string& context) {
  if (!json.is_object() || !json.contains("t_m") || !json.contains("q_wxyz"))
    throw ConfigError(context + ": a pose needs 't_m' and 'q_wxyz'");
  const auto& q = json["q_wxyz"];
  if (!q.is_array() || q.size() != 4) throw ConfigError(context + ".q_wxyz: expected 4 numbers");
  const Eigen::Quaterniond rotation(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                    q[3].get<double>());
  if (std::abs(rotation.norm() - 1.0) > 1e-3)
    throw ConfigError(context + ".q_wxyz: quaternion is not unit-norm");
  return Rigid3d(rotation, Vector3FromJson(json["t_m"], context + ".t_m"));
}

}  // namespace monotag
