#include "marker_front_end.h"

#include "monotag/core/errors.h"
#include "monotag/core/hash.h"
#include "monotag/core/logging.h"
#include "monotag/frontend/marker_dictionary.h"
#include "monotag/plugins/detector_registry.h"

#include <spdlog/spdlog.h>

namespace monotag {
namespace {

const char* RoleName(MarkerRole role) {
  switch (role) {
    case MarkerRole::kAnchor:
      return "anchor";
    case MarkerRole::kBoard:
      return "board";
    case MarkerRole::kConstellation:
      return "wrist";
    case MarkerRole::kUndeclared:
      return "undeclared";
  }
  return "undeclared";
}

// What admission results depend on besides the pixels: detector, admission settings,
// camera and the declared markers (roles and sides).
std::string ObservationKey(const RunConfig& config, const Camera& camera, const MarkerConfig& markers) {
  nlohmann::json json = config.ToJson();
  nlohmann::json key = {{"detector", json["detector"]}, {"detector_config", json[json["detector"].get<std::string>()]},
                        {"admission", json["admission"]}, {"camera_model", CameraModelName(camera.model())},
                        {"camera", camera.params()}, {"size", {camera.width(), camera.height()}},
                        {"dictionary", markers.dictionary}, {"anchors", nlohmann::json::array()}};
  for (const auto& [id, side] : markers.anchor_side_m) key["anchors"].push_back({id, side});
  for (const auto* groups : {&markers.boards, &markers.constellations})
    for (const auto& g : *groups)
      for (const auto& m : g.markers) key["anchors"].push_back({m.id, m.side_m, g.name});
  Fnv1aHash hash;
  hash.Add(key.dump());
  return hash.hex();
}

}  // namespace

MarkerSetup PrepareMarkerSetup(const RunArgs& args, RunConfig config, const Recording& recording) {
  const std::string markers_path = !args.markers.empty() ? args.markers : recording.markers_path;
  if (markers_path.empty())
    throw ConfigError("no marker configuration for '" + args.input + "': give --markers markers.json");
  MarkerConfig markers = ReadMarkerConfig(markers_path);
  // The built-in detectors read the markers' dictionary unless the config names one.
  if (config.detector == "aruco" && !config.detector_config.contains("dictionary"))
    config.detector_config["dictionary"] = markers.dictionary;
  if (config.detector == "apriltag" && !config.detector_config.contains("family"))
    config.detector_config["family"] = markers.dictionary;
  std::string key = ObservationKey(config, *recording.camera, markers);
  ObservationCache cache(args.out, key);
  return {std::move(markers), std::move(config), key, std::move(cache)};
}

MarkerFrontEnd::MarkerFrontEnd(const MarkerSetup& setup, const std::string& observations_path)
    : setup_(setup),
      detector_(CreateMarkerDetector(setup.config.detector, setup.config.detector_config)),
      admission_(setup.config.admission),
      observations_(observations_path, setup.cache_key) {
  if (detector_->dictionary() != setup.markers.dictionary)
    throw ConfigError("detector dictionary " + detector_->dictionary() + " differs from " + setup.markers.dictionary +
                      " of the marker configuration");
  admission_.cells = MakeMarkerPattern(setup.markers.dictionary, 0).cells;
}

FrameMarkerResult MarkerFrontEnd::Process(const RecordingFrame& frame, const Camera& camera) {
  const MarkerConfig& config = setup_.markers;
  const std::string image_hash = ImageHash(frame.image);
  std::vector<AdmittedMarker> admitted;
  if (const std::vector<AdmittedMarker>* cached = setup_.cache.Find(frame.index, image_hash)) {
    admitted = *cached;
    ++cache_hits_;
  } else {
    for (const MarkerDetection& d : detector_->Detect(frame.image)) {
      if (config.RoleOf(d.id) == MarkerRole::kUndeclared) {
        // Textures decode as valid ids of small dictionaries: only declared ids count.
        AdmittedMarker m;
        m.detection = d;
        m.reason = "undeclared_id";
        m.ambiguity = MarkerAmbiguity::kAssistOnly;
        admitted.push_back(m);
      } else {
        admitted.push_back(AdmitMarker(d, *config.SideOf(d.id), camera, frame.image, admission_));
      }
    }
  }
  ++frames_;
  for (const AdmittedMarker& m : admitted) {
    if (config.RoleOf(m.detection.id) == MarkerRole::kUndeclared)
      ++undeclared_ids_[m.detection.id];
    else
      ++declared_detections_;
  }
  // Kept as the run goes: an interrupted run leaves its detections in OUT.partial.
  observations_.Append(frame.index, image_hash, admitted);
  FrameMarkerResult result;
  for (AdmittedMarker& m : admitted) {
    const MarkerRole role = config.RoleOf(m.detection.id);
    if (role == MarkerRole::kAnchor || role == MarkerRole::kBoard) {
      history_.Apply(frame.timestamp_ns, camera, admission_.corner_sigma_px, &m);
      result.static_markers.push_back(m);
    }
    result.quads.push_back(m.detection.corners_px);
    result.records.push_back({m, RoleName(role)});
  }
  result.wrists = MeasureWrists(camera, admitted, config.constellations);
  return result;
}

void MarkerFrontEnd::WarnIfNoDeclaredMarkerWasSeen() const {
  if (declared_detections_ > 0 || frames_ == 0) return;
  const std::string& dictionary = setup_.markers.dictionary;
  if (undeclared_ids_.empty()) {
    Log()->warn("no marker of dictionary {} was detected in any of the {} frames: is it the dictionary the markers "
                "were printed from?", dictionary, frames_);
    return;
  }
  std::string ids;
  int listed = 0;
  for (const auto& [id, count] : undeclared_ids_) {
    if (listed++ == 8) {
      ids += ", ...";
      break;
    }
    ids += (ids.empty() ? "" : ", ") + std::to_string(id) + " (" + std::to_string(count) + "x)";
  }
  Log()->warn("none of the declared marker ids was detected in the {} frames; dictionary {} decoded only the "
              "undeclared ids {}: check the ids and the dictionary in markers.json", frames_, dictionary, ids);
}

}  // namespace monotag
