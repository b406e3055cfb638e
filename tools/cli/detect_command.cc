#include "detect_command.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "detection_drawing.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_overrides.h"
#include "monotag/core/logging.h"
#include "monotag/core/json_geometry.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/frontend/marker_config.h"
#include "monotag/frontend/marker_dictionary.h"
#include "monotag/frontend/recording.h"
#include "monotag/plugins/detector_registry.h"
#include "monotag/core/output_guard.h"
#include "monotag/run/progress.h"

namespace monotag::cli {
namespace {

struct DetectArgs {
  std::string input;
  std::string detector = "aruco";
  std::string dictionary;
  std::vector<std::string> sets;
  std::string json;
  std::string annotate;
  std::string calib;
  std::string markers;
  bool calib_scale = false;
  bool force = false;
};

// The detector's sub-config (its section of the effective config: "aruco", "apriltag", or
// "plugin" for external ones) and the admission options, the same sections as `monotag
// run` reads, with --dictionary and --set applied.
struct DetectConfig {
  nlohmann::json detector;
  AdmissionOptions admission;
};

DetectConfig ReadDetectConfig(const DetectArgs& args) {
  const std::string section = IsExternalPluginPath(args.detector) ? "plugin" : args.detector;
  nlohmann::json config = {{section, nlohmann::json::object()}};
  if (!args.dictionary.empty()) {
    if (section == "aruco") config[section]["dictionary"] = args.dictionary;
    else if (section == "apriltag") config[section]["family"] = args.dictionary;
    else throw ConfigError("--dictionary applies to the built-in detectors; set plugin.* for external ones");
  }
  ApplyOverrides(&config, args.sets);
  DetectConfig result;
  for (const auto& item : config.items()) {
    if (item.key() == "admission") {
      ReadOptions(item.value(), "admission", &result.admission);
      std::string error;
      if (!OptionsAreValid(result.admission, "admission", &error)) throw ConfigError(error);
    } else if (item.key() != section) {
      throw ConfigError("--set " + item.key() + ".*: detect reads only '" + section + ".*' and 'admission.*'");
    }
  }
  result.detector = config[section];
  return result;
}

void RunDetect(const DetectArgs& args) {
  RefuseToOverwrite(args.json, args.force);
  RefuseToOverwrite(args.annotate, args.force);
  Recording recording = OpenRecording(args.input, {}, args.calib);
  // Admission needs the camera and the declared marker sizes: from the flags, or the
  // recording folder's own files. Without them detections are reported raw.
  const std::string markers_path = !args.markers.empty() ? args.markers : recording.markers_path;
  std::optional<MarkerConfig> marker_config;
  if (!markers_path.empty() && recording.camera) marker_config = ReadMarkerConfig(markers_path);
  if (!args.markers.empty() && !recording.camera)
    throw ConfigError("detect: --markers needs a camera calibration for admission (--calib)");
  // Without --dictionary, a built-in detector reads the markers' dictionary.
  DetectArgs effective = args;
  const std::string markers_dictionary =
      marker_config ? marker_config->dictionary : (!markers_path.empty() ? ReadMarkerConfig(markers_path).dictionary : "");
  if (effective.dictionary.empty() && !IsExternalPluginPath(args.detector)) effective.dictionary = markers_dictionary;
  DetectConfig config = ReadDetectConfig(effective);
  auto detector = CreateMarkerDetector(args.detector, config.detector);
  if (marker_config) config.admission.cells = MakeMarkerPattern(marker_config->dictionary, 0).cells;
  const int64_t count = recording.frames->frame_count();
  std::unique_ptr<AnnotationWriter> annotations;
  if (!args.annotate.empty()) annotations = std::make_unique<AnnotationWriter>(args.annotate, count == 1);

  nlohmann::json frames = nlohmann::json::array();
  Progress progress("detect");
  RecordingFrame frame;
  int64_t total_detections = 0;
  std::optional<Camera> camera;
  while (recording.frames->Next(&frame)) {
    const std::vector<MarkerDetection> detections = detector->Detect(frame.image);
    if (marker_config && !camera) camera = recording.camera->ForImageSize(frame.image.width, frame.image.height, args.calib_scale);
    nlohmann::json list = nlohmann::json::array();
    for (const MarkerDetection& d : detections) {
      nlohmann::json corners = nlohmann::json::array();
      for (const auto& c : d.corners_px) corners.push_back({c.x(), c.y()});
      nlohmann::json entry = {{"id", d.id}, {"corners_px", corners}};
      if (d.decision_margin >= 0) entry["decision_margin"] = d.decision_margin;
      if (d.hamming >= 0) entry["hamming"] = d.hamming;
      if (marker_config) {
        const auto side = marker_config->SideOf(d.id);
        if (!side) {
          entry["accepted"] = false;
          entry["reason"] = "undeclared_id";
        } else {
          const AdmittedMarker m = AdmitMarker(d, *side, *camera, frame.image, config.admission);
          entry["accepted"] = m.accepted;
          entry["reason"] = m.reason;
          entry["ambiguity"] = MarkerAmbiguityName(m.ambiguity);
          entry["rms_px"] = m.rms_px;
          entry["incidence_deg"] = m.incidence_deg;
          if (m.best()) entry["camera_from_marker"] = PoseToJson(m.best()->camera_from_marker);
        }
      }
      list.push_back(entry);
    }
    total_detections += static_cast<int64_t>(detections.size());
    frames.push_back({{"frame", frame.index}, {"timestamp_s", NsToSeconds(frame.timestamp_ns)}, {"detections", list}});
    if (annotations) annotations->Write(frame.index, frame.timestamp_ns, frame.image, detections);
    progress.Update(static_cast<int>(frame.index + 1), static_cast<int>(count));
  }
  progress.Finish();
  if (annotations) annotations->Finish();
  const nlohmann::json out = {{"schema", "monotag.detections/1"},
                              {"input", args.input},
                              {"detector", detector->name()},
                              {"dictionary", detector->dictionary()},
                              {"config", detector->config()},
                              {"admission", OptionsToJson(config.admission)},
                              {"frames", frames}};
  if (!args.json.empty()) WriteFileAtomically(args.json, out.dump(1) + "\n");
  Log()->info("detect: {} detections in {} frames ({} '{}')", total_detections, frames.size(), detector->name(),
              detector->dictionary());
}

}  // namespace

void AddDetectCommand(CLI::App* app) {
  auto args = std::make_shared<DetectArgs>();
  CLI::App* cmd = app->add_subcommand("detect", "Detect markers in an image, image folder, video or recording");
  cmd->add_option("input", args->input, "Image, image folder, video, EuRoC folder or recording folder")->required();
  cmd->add_option("--detector", args->detector, "aruco, apriltag or a path to a plugin .so");
  cmd->add_option("--dictionary", args->dictionary, "Dictionary (DICT_4X4_50, DICT_APRILTAG_36h11, tag36h11, ...)");
  cmd->add_option("--set", args->sets, "Override a config key: section.key=value (repeatable)");
  cmd->add_option("--json", args->json, "Write detections as JSON");
  cmd->add_option("--annotate", args->annotate, "Write annotated frames: FILE.png, FILE.avi or a folder");
  cmd->add_option("--calib", args->calib, "Camera calibration: with --markers, detections are also admitted");
  cmd->add_option("--markers", args->markers, "Marker configuration (markers.json) for admission");
  cmd->add_flag("--calib-scale", args->calib_scale, "Scale a calibration made at another resolution (same aspect ratio)");
  cmd->add_flag("--force", args->force, "Replace existing outputs");
  cmd->callback([args] { RunDetect(*args); });
}

}  // namespace monotag::cli
