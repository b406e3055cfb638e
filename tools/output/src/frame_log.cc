#include "monotag/output/frame_log.h"

#include <cmath>

#include "monotag/core/errors.h"
#include "monotag/core/json_geometry.h"

namespace monotag {
namespace {

// Fixed decimals keep files small and byte-stable.
double Round(double value, double scale) { return std::round(value * scale) / scale; }

nlohmann::json RecoveryJson(const FrameRecovery& r) {
  return {{"method", r.method},
          {"inliers", r.inliers},
          {"rms_px", Round(r.rms_px, 1e4)},
          {"available_after_s", Round(r.available_after_s, 1e6)}};
}

nlohmann::json CameraJson(const CameraRecord& c) {
  const AnchorConsistency& a = c.anchor_consistency;
  return {{"valid", c.valid},
          {"world_from_camera", c.valid ? PoseToJson(c.world_from_camera) : nlohmann::json()},
          {"source", c.source},
          {"metric_state", c.metric_state},
          {"map_id", c.map_id.empty() ? nlohmann::json() : nlohmann::json(c.map_id)},
          {"map_revision", c.map_revision},
          {"recovered", c.recovered ? RecoveryJson(*c.recovered) : nlohmann::json()},
          {"metric_recovered_later", c.metric_recovered_later},
          {"inliers", c.inliers},
          {"rms_px", Round(c.rms_px, 1e4)},
          {"confidence", Round(c.confidence, 1e4)},
          {"anchor_consistency",
           {{"status", a.status}, {"marker_ids", a.marker_ids}, {"max_rms_px", Round(a.max_rms_px, 1e4)}}},
          {"reason", c.reason}};
}

}  // namespace

void FrameLog::Add(int64_t frame, TimestampNs timestamp_ns, std::vector<MarkerRecord> markers,
                   std::vector<WristMeasurement> wrists) {
  FrameRecord record;
  record.frame = frame;
  record.timestamp_ns = timestamp_ns;
  record.markers = std::move(markers);
  for (WristMeasurement& w : wrists) record.wrists.push_back({std::move(w), false, Rigid3d()});
  records_.push_back(std::move(record));
}

void FrameLog::AttachCameras(const std::vector<CameraRecord>& cameras) {
  MONOTAG_CHECK(cameras.size() == records_.size(), "frame log: " + std::to_string(records_.size()) + " frames, " +
                                                       std::to_string(cameras.size()) + " camera blocks");
  for (size_t i = 0; i < records_.size(); ++i) {
    MONOTAG_CHECK(cameras[i].frame == records_[i].frame, "frame log: camera block of frame " +
                                                             std::to_string(cameras[i].frame) + " for frame " +
                                                             std::to_string(records_[i].frame));
    records_[i].camera = cameras[i];
    const CameraRecord& c = records_[i].camera;
    for (WristRecord& wrist : records_[i].wrists) {
      wrist.in_world = wrist.measured.valid && c.valid && c.metric_state == "metric";
      wrist.world_from_body = wrist.in_world ? c.world_from_camera * wrist.measured.camera_from_body : Rigid3d();
    }
  }
}

std::vector<int> FrameLog::ReevaluateWristShortGaps(const std::vector<RigidMarkerGroup>& constellations,
                                                   const WristOptions& options) {
  std::vector<int> changed;
  for (size_t c = 0; c < constellations.size(); ++c) {
    WristSequence sequence;
    for (FrameRecord& record : records_) {
      MONOTAG_CHECK(record.wrists.size() == constellations.size(), "frame log: wrists of another configuration");
      sequence.times.push_back(record.timestamp_ns);
      std::vector<const AdmittedMarker*> markers;
      for (const MarkerRecord& m : record.markers) markers.push_back(&m.admission);
      sequence.markers.push_back(std::move(markers));
      sequence.measurements.push_back(&record.wrists[c].measured);
    }
    changed.push_back(ReevaluateShortGaps(constellations[c], sequence, options));
  }
  return changed;
}

nlohmann::json FrameRecordToJson(const FrameRecord& record) {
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
  nlohmann::json wrists = nlohmann::json::object();
  for (const WristRecord& w : record.wrists) {
    const WristMeasurement& m = w.measured;
    wrists[m.name] = {{"valid", m.valid},
                      {"camera_from_body", m.valid ? PoseToJson(m.camera_from_body) : nlohmann::json()},
                      {"world_from_body", w.in_world ? PoseToJson(w.world_from_body) : nlohmann::json()},
                      {"marker_ids", m.marker_ids},
                      {"rms_px", Round(m.rms_px, 1e4)},
                      {"source", m.valid ? nlohmann::json(m.source) : nlohmann::json()},
                      {"reason", m.reason}};
  }
  return {{"schema", "monotag.frame/1"},
          {"frame", record.frame},
          {"timestamp_s", NsToSeconds(record.timestamp_ns)},
          {"camera", CameraJson(record.camera)},
          {"markers", markers},
          {"wrists", wrists}};
}

}  // namespace monotag
