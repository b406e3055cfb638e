// summary.json's shared part (run_output.h).

#include <algorithm>
#include <map>

#include "monotag/output/run_output.h"

namespace monotag {
namespace {

bool HasAdmittedStaticMarker(const FrameRecord& record) {
  return std::any_of(record.markers.begin(), record.markers.end(), [](const MarkerRecord& m) {
    return m.admission.accepted && (m.role == "anchor" || m.role == "board");
  });
}

// Frames the marker-only reconstruction posed and then vetoed as a switch of subset or flip.
int VetoedFrames(const std::map<std::string, int>& invalid_reasons) {
  int vetoed = 0;
  for (const char* reason : {"subset_switch_veto", "flip_switch_veto"}) {
    const auto it = invalid_reasons.find(reason);
    if (it != invalid_reasons.end()) vetoed += it->second;
  }
  return vetoed;
}

// Why nothing was published, in words a user can act on.
std::string NoPoseBecause(const std::map<std::string, int>& invalid_reasons, const std::string& mode) {
  if (invalid_reasons.count("map_not_metric"))
    return "the visual map never became metric (no anchor observation strong enough to give its scale)";
  if (mode == "markers") return "no frame had enough admitted markers of a reconstructed marker map";
  if (invalid_reasons.count("initialization_low_parallax") || invalid_reasons.count("initialization_too_few_points"))
    return "the camera never moved enough for a monocular initialisation (no parallax)";
  return "the monocular initialisation never succeeded";
}

// Per constellation: frames where any of its markers was detected, where its pose was
// measured, and where it is in the world (a valid metric camera pose too), with the
// reasons of the frames that saw it without a pose.
nlohmann::json WristYields(const FrameLog& log) {
  nlohmann::json yields = nlohmann::json::object();
  if (log.empty()) return yields;
  for (size_t c = 0; c < log.records().front().wrists.size(); ++c) {
    int seen = 0, measured = 0, in_world = 0;
    std::map<std::string, int> reasons;
    for (const FrameRecord& r : log.records()) {
      const WristRecord& w = r.wrists[c];
      seen += w.measured.reason != "not_seen";
      measured += w.measured.valid;
      in_world += w.in_world;
      if (!w.measured.valid && w.measured.reason != "not_seen") ++reasons[w.measured.reason];
    }
    const double n = static_cast<double>(log.size());
    yields[log.records().front().wrists[c].measured.name] = {
        {"frames_seen", seen},         {"frames_measured", measured},     {"frames_in_world", in_world},
        {"measured_fraction", measured / n}, {"in_world_fraction", in_world / n}, {"unmeasured_reasons", reasons}};
  }
  return yields;
}

}  // namespace

nlohmann::json RunSummaryJson(const RunDescription& run, const FrameLog& log, const Publication& publication) {
  std::map<std::string, int> invalid_reasons, valid_by_source, valid_per_map, event_counts, recovered;
  int valid = 0, recovered_later = 0, frames_with_admitted = 0, valid_with_admitted = 0, valid_after_first_marker = 0;
  int64_t first_admitted_frame = -1;
  for (const FrameRecord& r : log.records()) {
    const bool admitted = HasAdmittedStaticMarker(r);
    frames_with_admitted += admitted;
    if (admitted && first_admitted_frame < 0) first_admitted_frame = r.frame;
    const CameraRecord& c = r.camera;
    if (!c.valid) {
      ++invalid_reasons[c.reason];
      continue;
    }
    ++valid;
    valid_with_admitted += admitted;
    ++valid_by_source[c.source];
    ++valid_per_map[c.map_id];
    recovered_later += c.metric_recovered_later;
    if (c.recovered) ++recovered[c.recovered->method];
    valid_after_first_marker += first_admitted_frame >= 0;
  }
  for (const MapEvent& e : publication.events) ++event_counts[EventTypeName(e.type)];
  const double n = static_cast<double>(std::max<size_t>(1, log.size()));
  nlohmann::json by_source = {{"orb", 0.0}, {"marker", 0.0}, {"marker+orb", 0.0}};
  for (const auto& [source, count] : valid_by_source) by_source[source] = count / n;
  nlohmann::json maps = nlohmann::json::array();
  for (const PublishedMap& map : publication.maps) {
    int registered = 0, candidates = 0;
    nlohmann::json contradicted = nlohmann::json::array();
    for (const PublishedMarker& m : map.markers) {
      (m.registered ? registered : candidates) += !m.side_contradicted;
      if (m.side_contradicted)
        contradicted.push_back({{"id", m.id}, {"declared_side_m", m.side_m}, {"measured_side_m", m.measured_side_m}});
    }
    const int map_valid = valid_per_map.count(map.map_id) ? valid_per_map.at(map.map_id) : 0;
    nlohmann::json entry = {{"map_id", map.map_id},       {"metric", map.metric},
                            {"published", map.published}, {"valid_frames", map_valid},
                            {"valid_fraction", map_valid / n}, {"registered_anchors", registered},
                            {"candidate_anchors", candidates}, {"side_contradicted_anchors", contradicted}};
    if (map.keyframes >= 0) entry["keyframes"] = map.keyframes;
    if (map.map_points >= 0) entry["map_points"] = map.map_points;
    maps.push_back(entry);
  }
  nlohmann::json summary = {{"schema", "monotag.summary/1"},
                            {"built_by", BuiltByJson()},
                            {"mode", run.mode},
                            {"input", run.input},
                            {"frames", log.size()},
                            {"valid_frames", valid},
                            {"valid_fraction", valid / n},
                            {"valid_fraction_by_source", by_source},
                            {"metric_recovered_later", recovered_later},
                            {"recovered_frames", recovered},
                            {"invalid_reasons", invalid_reasons},
                            {"vetoed_frames", VetoedFrames(invalid_reasons)},
                            {"maps", maps},
                            {"num_maps", publication.maps.size()},
                            {"events", event_counts}};
  if (run.uses_markers) {
    const int64_t after = first_admitted_frame < 0 ? 0 : static_cast<int64_t>(log.size()) - first_admitted_frame;
    summary["frames_with_admitted_marker"] = frames_with_admitted;
    summary["first_admitted_marker_frame"] = first_admitted_frame;
    summary["valid_fraction_after_first_marker"] = after > 0 ? static_cast<double>(valid_after_first_marker) / after : 0.0;
    // Of the frames with an admitted marker, the share published (a frame posed by ORB alone
    // is not one of them: in mode full the plain ratio of counts exceeded 1).
    summary["coverage_of_marker_frames"] =
        frames_with_admitted > 0 ? static_cast<double>(valid_with_admitted) / frames_with_admitted : 0.0;
  }
  if (valid == 0) summary["no_pose_because"] = NoPoseBecause(invalid_reasons, run.mode);
  summary["wrists"] = WristYields(log);
  return summary;
}

}  // namespace monotag
