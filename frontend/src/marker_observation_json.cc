#include "monotag/frontend/marker_observation_json.h"

#include <nlohmann/json.hpp>

#include "monotag/core/errors.h"

namespace monotag {
namespace {

nlohmann::json PoseJson(const Rigid3d& pose) {
  const Eigen::Quaterniond& q = pose.rotation;
  return {q.x(), q.y(), q.z(), q.w(), pose.translation.x(), pose.translation.y(), pose.translation.z()};
}

Rigid3d PoseFrom(const nlohmann::json& j) {
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(j.at(3).get<double>(), j.at(0).get<double>(), j.at(1).get<double>(),
                                     j.at(2).get<double>());
  pose.translation = Eigen::Vector3d(j.at(4).get<double>(), j.at(5).get<double>(), j.at(6).get<double>());
  return pose;
}

MarkerAmbiguity AmbiguityFrom(const std::string& name) {
  if (name == "resolved") return MarkerAmbiguity::kResolved;
  if (name == "unresolved") return MarkerAmbiguity::kUnresolved;
  return MarkerAmbiguity::kAssistOnly;
}

}  // namespace

nlohmann::json AdmittedMarkerToJson(const AdmittedMarker& m) {
  nlohmann::json corners = nlohmann::json::array();
  for (const auto& c : m.detection.corners_px) corners.push_back({c.x(), c.y()});
  nlohmann::json hypotheses = nlohmann::json::array();
  for (const auto& h : m.hypotheses) hypotheses.push_back({{"pose", PoseJson(h.camera_from_marker)}, {"rms_px", h.rms_px}});
  std::vector<double> covariance(m.covariance.data(), m.covariance.data() + 36);
  return {{"id", m.detection.id},
          {"corners_px", corners},
          {"decision_margin", m.detection.decision_margin},
          {"hamming", m.detection.hamming},
          {"side_m", m.side_m},
          {"accepted", m.accepted},
          {"reason", m.reason},
          {"ambiguity", MarkerAmbiguityName(m.ambiguity)},
          {"hypotheses", hypotheses},
          {"rms_px", m.rms_px},
          {"min_side_px", m.min_side_px},
          {"area_px2", m.area_px2},
          {"incidence_deg", m.incidence_deg},
          {"contrast", m.contrast},
          {"covariance", covariance}};
}

AdmittedMarker AdmittedMarkerFromJson(const nlohmann::json& j) {
  try {
    AdmittedMarker m;
    m.detection.id = j.at("id").get<int>();
    for (int k = 0; k < 4; ++k)
      m.detection.corners_px[k] = Eigen::Vector2d(j.at("corners_px").at(k).at(0).get<double>(),
                                                  j.at("corners_px").at(k).at(1).get<double>());
    m.detection.decision_margin = j.at("decision_margin").get<double>();
    m.detection.hamming = j.at("hamming").get<int>();
    m.side_m = j.at("side_m").get<double>();
    m.accepted = j.at("accepted").get<bool>();
    m.reason = j.at("reason").get<std::string>();
    m.ambiguity = AmbiguityFrom(j.at("ambiguity").get<std::string>());
    for (const auto& h : j.at("hypotheses")) m.hypotheses.push_back({PoseFrom(h.at("pose")), h.at("rms_px").get<double>()});
    m.rms_px = j.at("rms_px").get<double>();
    m.min_side_px = j.at("min_side_px").get<double>();
    m.area_px2 = j.at("area_px2").get<double>();
    m.incidence_deg = j.at("incidence_deg").get<double>();
    m.contrast = j.at("contrast").get<double>();
    const std::vector<double> covariance = j.at("covariance").get<std::vector<double>>();
    if (covariance.size() != 36) throw IoError("cached marker covariance must have 36 entries");
    m.covariance = Eigen::Map<const Matrix6d>(covariance.data());
    return m;
  } catch (const nlohmann::json::exception& error) {
    throw IoError(std::string("malformed cached marker observation: ") + error.what());
  }
}

}  // namespace monotag
