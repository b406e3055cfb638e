#include "frame_record.h"

#include "monotag/core/json_geometry.h"

namespace monotag::cli {
namespace {

// Fixed decimals keep files small and byte-stable.
double Round(double value, double scale) { return std::round(value * scale) / scale; }

}  // namespace

nlohmann::json FrameRecordToJson(const FrameRecord& record) {
  const CameraRecord& c = record.camera;
  nlohmann::json camera = {{"valid", c.valid},
                           {"world_from_camera", c.valid ? PoseToJson(c.world_from_camera) : nlohmann::json()},
                           {"source", c.source},
                           {"metric_state", c.metric_state},
                           {"map_id", c.map_id.empty() ? nlohmann::json() : nlohmann::json(c.map_id)},
                           {"map_revision", c.map_revision},
                           {"recovered", nullptr},
                           {"metric_recovered_later", c.metric_recovered_later},
                           {"inliers", c.inliers},
                           {"rms_px", Round(c.rms_px, 1e4)},
                           {"confidence", Round(c.confidence, 1e4)},
                           {"anchor_consistency",
                            {{"status", c.consistency},
                             {"marker_ids", c.consistency_marker_ids},
                             {"max_rms_px", Round(c.consistency_max_rms_px, 1e4)}}},
                           {"reason", c.reason}};
  nlohmann::json markers = nlohmann::json::array();
  for (const MarkerRecord& m : record.markers) {
    const AdmittedMarker& a = m.admission;
    nlohmann::json corners = nlohmann::json::array();
    for (const auto& p : a.detection.corners_px) corners.push_back({Round(p.x(), 1e4), Round(p.y(), 1e4)});
    markers.push_back({{"id", a.detection.id},
                       {"role", m.role},
                       {"corners_px", corners},
                       {"accepted", a.accepted},
                       {"reason", a.reason},
                       {"ambiguity", MarkerAmbiguityName(a.ambiguity)},
                       {"rms_px", Round(a.rms_px, 1e4)}});
  }
  return {{"schema", "monotag.frame/1"},
          {"frame", record.frame},
          {"timestamp_s", NsToSeconds(record.timestamp_ns)},
          {"camera", camera},
          {"markers", markers},
          {"wrists", nlohmann::json::object()}};
}

}  // namespace monotag::cli
