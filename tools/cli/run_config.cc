#include "run_config.h"

#include <algorithm>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/json_fields.h"
#include "monotag/core/json_overrides.h"
#include "monotag/plugins/detector_registry.h"

namespace monotag::cli {
namespace {

std::string DetectorSection(const std::string& detector) {
  return IsExternalPluginPath(detector) ? "plugin" : detector;
}

nlohmann::json AdmissionJson(const AdmissionOptions& a) {
  return {{"border_margin_px", a.border_margin_px},     {"min_side_px", a.min_side_px},
          {"min_area_px2", a.min_area_px2},             {"max_incidence_deg", a.max_incidence_deg},
          {"min_contrast", a.min_contrast},             {"max_corner_rms_px", a.max_corner_rms_px},
          {"ambiguity_angle_deg", a.ambiguity_angle_deg}, {"ambiguity_centre_m", a.ambiguity_centre_m},
          {"ambiguity_rms_px", a.ambiguity_rms_px},     {"corner_sigma_px", a.corner_sigma_px}};
}

void ReadAdmission(const nlohmann::json& json, AdmissionOptions* a) {
  JsonFields f(json, "admission");
  f.Get("border_margin_px", &a->border_margin_px);
  f.Get("min_side_px", &a->min_side_px);
  f.Get("min_area_px2", &a->min_area_px2);
  f.Get("max_incidence_deg", &a->max_incidence_deg);
  f.Get("min_contrast", &a->min_contrast);
  f.Get("max_corner_rms_px", &a->max_corner_rms_px);
  f.Get("ambiguity_angle_deg", &a->ambiguity_angle_deg);
  f.Get("ambiguity_centre_m", &a->ambiguity_centre_m);
  f.Get("ambiguity_rms_px", &a->ambiguity_rms_px);
  f.Get("corner_sigma_px", &a->corner_sigma_px);
  f.Finish();
  if (!(a->max_corner_rms_px > 0) || !(a->corner_sigma_px > 0) || a->min_side_px < 0 || a->border_margin_px < 0)
    throw ConfigError("admission: thresholds must be positive");
}

nlohmann::json ReconstructionJson(const MarkerReconstructionOptions& r) {
  return {{"min_pair_support", r.min_pair_support}, {"pair_agreement_deg", r.pair_agreement_deg},
          {"pair_agreement_m", r.pair_agreement_m}, {"inlier_rms_px", r.inlier_rms_px},
          {"max_frame_rms_px", r.max_frame_rms_px}, {"subset_veto_jump_m", r.subset_veto_jump_m},
          {"subset_veto_min_unexplained", r.subset_veto_min_unexplained}, {"ba_sigma_px", r.bundle.sigma_px},
          {"ba_huber_px", r.bundle.huber_px},       {"ba_max_iterations", r.bundle.max_iterations}};
}

void ReadReconstruction(const nlohmann::json& json, MarkerReconstructionOptions* r) {
  JsonFields f(json, "marker_map");
  f.Get("min_pair_support", &r->min_pair_support);
  f.Get("pair_agreement_deg", &r->pair_agreement_deg);
  f.Get("pair_agreement_m", &r->pair_agreement_m);
  f.Get("inlier_rms_px", &r->inlier_rms_px);
  f.Get("max_frame_rms_px", &r->max_frame_rms_px);
  f.Get("subset_veto_jump_m", &r->subset_veto_jump_m);
  f.Get("subset_veto_min_unexplained", &r->subset_veto_min_unexplained);
  f.Get("ba_sigma_px", &r->bundle.sigma_px);
  f.Get("ba_huber_px", &r->bundle.huber_px);
  f.Get("ba_max_iterations", &r->bundle.max_iterations);
  f.Finish();
  if (r->min_pair_support < 1) throw ConfigError("marker_map.min_pair_support must be >= 1");
  if (!(r->subset_veto_jump_m > 0) || r->subset_veto_min_unexplained < 1)
    throw ConfigError("marker_map: subset_veto_jump_m must be positive and subset_veto_min_unexplained >= 1");
  if (!(r->bundle.sigma_px > 0) || !(r->bundle.huber_px > 0)) throw ConfigError("marker_map: ba_sigma_px and ba_huber_px must be positive");
}

nlohmann::json TrackerJson(const MonocularTrackerOptions& t) {
  return {{"orb_features", t.orb.num_features},
          {"keyframe_interval", t.keyframe_interval},
          {"keyframe_inlier_ratio", t.keyframe_inlier_ratio},
          {"keyframe_min_inliers", t.keyframe_min_inliers},
          {"weak_keyframe_interval", t.weak_keyframe_interval},
          {"search_radius_px", t.tracking.search_radius_px},
          {"min_tracking_inliers", t.tracking.min_inliers},
          {"min_parallax_deg", t.triangulation.min_parallax_deg},
          {"min_baseline_depth_ratio", t.triangulation.min_baseline_depth_ratio},
          {"triangulation_neighbours", t.triangulation_neighbours},
          {"max_lost_frames", t.max_lost_frames},
          {"relocalization_keyframes", t.relocalization_keyframes},
          {"relocalization_places", t.relocalization_places},
          {"final_bundle_iterations", t.final_bundle_iterations},
          {"loop_closure", t.loop.enabled},
          {"marker_loop_closure", t.loop.markers},
          {"marker_loop_min_correction_m", t.loop.marker_min_correction_m},
          {"cull_points", t.cull_points},
          {"fuse_points", t.fuse_points},
          {"cull_keyframes", t.cull_keyframes},
          {"merge_maps", t.merge_maps},
          {"merge_by_place", t.merge_by_place},
          {"anchor_merge_min_keyframes", t.anchor_merge.min_keyframes},
          {"anchor_merge_min_span_s", t.anchor_merge.min_span_s},
          {"anchor_merge_max_rms_px", t.anchor_merge.max_rms_px},
          {"merge_max_anchor_disagreement_m", t.merge_max_anchor_disagreement_m},
          {"loop_min_inliers", t.loop.min_inliers},
          {"loop_min_consistency", t.loop.min_consistency}};
}

void ReadTracker(const nlohmann::json& json, MonocularTrackerOptions* t) {
  JsonFields f(json, "tracker");
  f.Get("orb_features", &t->orb.num_features);
  f.Get("keyframe_interval", &t->keyframe_interval);
  f.Get("keyframe_inlier_ratio", &t->keyframe_inlier_ratio);
  f.Get("keyframe_min_inliers", &t->keyframe_min_inliers);
  f.Get("weak_keyframe_interval", &t->weak_keyframe_interval);
  f.Get("search_radius_px", &t->tracking.search_radius_px);
  f.Get("min_tracking_inliers", &t->tracking.min_inliers);
  f.Get("min_parallax_deg", &t->triangulation.min_parallax_deg);
  f.Get("min_baseline_depth_ratio", &t->triangulation.min_baseline_depth_ratio);
  f.Get("triangulation_neighbours", &t->triangulation_neighbours);
  f.Get("max_lost_frames", &t->max_lost_frames);
  f.Get("relocalization_keyframes", &t->relocalization_keyframes);
  f.Get("relocalization_places", &t->relocalization_places);
  f.Get("final_bundle_iterations", &t->final_bundle_iterations);
  f.Get("loop_closure", &t->loop.enabled);
  f.Get("marker_loop_closure", &t->loop.markers);
  f.Get("marker_loop_min_correction_m", &t->loop.marker_min_correction_m);
  f.Get("cull_points", &t->cull_points);
  f.Get("fuse_points", &t->fuse_points);
  f.Get("cull_keyframes", &t->cull_keyframes);
  f.Get("merge_maps", &t->merge_maps);
  f.Get("merge_by_place", &t->merge_by_place);
  f.Get("anchor_merge_min_keyframes", &t->anchor_merge.min_keyframes);
  f.Get("anchor_merge_min_span_s", &t->anchor_merge.min_span_s);
  f.Get("anchor_merge_max_rms_px", &t->anchor_merge.max_rms_px);
  f.Get("merge_max_anchor_disagreement_m", &t->merge_max_anchor_disagreement_m);
  f.Get("loop_min_inliers", &t->loop.min_inliers);
  f.Get("loop_min_consistency", &t->loop.min_consistency);
  f.Finish();
  // One key per message, with the value that broke the rule.
  const auto require = [](bool ok, const std::string& key, double value, const std::string& rule) {
    if (!ok) {
      std::ostringstream message;
      message << "tracker." << key << " must be " << rule << ", got " << value;
      throw ConfigError(message.str());
    }
  };
  require(t->orb.num_features >= 100, "orb_features", t->orb.num_features, ">= 100");
  require(t->keyframe_interval >= 1, "keyframe_interval", t->keyframe_interval, ">= 1");
  require(t->keyframe_inlier_ratio > 0 && t->keyframe_inlier_ratio <= 1, "keyframe_inlier_ratio",
          t->keyframe_inlier_ratio, "in (0, 1]");
  require(t->keyframe_min_inliers >= 0, "keyframe_min_inliers", t->keyframe_min_inliers, ">= 0");
  require(t->weak_keyframe_interval >= 1, "weak_keyframe_interval", t->weak_keyframe_interval, ">= 1");
  require(t->tracking.min_inliers >= 6, "min_tracking_inliers", t->tracking.min_inliers, ">= 6");
  require(t->tracking.search_radius_px > 0, "search_radius_px", t->tracking.search_radius_px, "positive");
  require(t->triangulation_neighbours >= 1, "triangulation_neighbours", t->triangulation_neighbours, ">= 1");
  require(t->triangulation.min_baseline_depth_ratio >= 0, "min_baseline_depth_ratio",
          t->triangulation.min_baseline_depth_ratio, ">= 0");
  require(t->max_lost_frames >= 0, "max_lost_frames", t->max_lost_frames, ">= 0");
  require(t->relocalization_keyframes >= 0, "relocalization_keyframes", t->relocalization_keyframes, ">= 0");
  require(t->relocalization_places >= 0, "relocalization_places", t->relocalization_places, ">= 0");
  require(t->final_bundle_iterations >= 0, "final_bundle_iterations", t->final_bundle_iterations, ">= 0");
  require(t->loop.marker_min_correction_m >= 0, "marker_loop_min_correction_m", t->loop.marker_min_correction_m,
          ">= 0");
  require(t->loop.min_consistency >= 0, "loop_min_consistency", t->loop.min_consistency, ">= 0");
  require(t->merge_max_anchor_disagreement_m > 0, "merge_max_anchor_disagreement_m",
          t->merge_max_anchor_disagreement_m, "positive");
  require(t->anchor_merge.min_keyframes >= 1, "anchor_merge_min_keyframes", t->anchor_merge.min_keyframes, ">= 1");
  require(t->anchor_merge.min_span_s >= 0, "anchor_merge_min_span_s", t->anchor_merge.min_span_s, ">= 0");
  require(t->anchor_merge.max_rms_px > 0, "anchor_merge_max_rms_px", t->anchor_merge.max_rms_px, "positive");
}

nlohmann::json MetricJson(const MetricOptions& m) {
  return {{"enabled", m.enabled},
          {"seed_max_rms_px", m.seed_max_rms_px},
          {"seed_min_side_px", m.seed_min_side_px},
          {"max_marker_rms_px", m.max_marker_rms_px},
          {"subset_veto_jump_m", m.subset_veto_jump_m},
          {"subset_veto_min_unexplained", m.subset_veto_min_unexplained},
          {"anchor_override_max_gap_s", m.anchor_override_max_gap_s},
          {"marker_sigma_px", m.marker_sigma_px},
          {"marker_huber_px", m.marker_huber_px},
          {"assist_weight", m.assist_weight},
          {"scale_min_observations", m.scale_min_observations},
          {"scale_min_keyframes", m.scale_min_keyframes},
          {"scale_min_translation_m", m.scale_min_translation_m},
          {"scale_max_residual_ratio", m.scale_max_residual_ratio},
          {"registration_min_keyframes", m.registration_min_keyframes},
          {"registration_min_baseline_m", m.registration_min_baseline_m},
          {"registration_max_disagreement_m", m.registration_max_disagreement_m},
          {"registration_max_disagreement_deg", m.registration_max_disagreement_deg},
          {"seeded_keyframe_baseline_ratio", m.seeded_keyframe_baseline_ratio},
          {"marker_keyframe_baseline_ratio", m.marker_keyframe_baseline_ratio},
          {"seed_max_rotation_disagreement_deg", m.seed_max_rotation_disagreement_deg},
          {"seed_max_direction_disagreement_deg", m.seed_max_direction_disagreement_deg},
          {"min_map_points_for_orb", m.min_map_points_for_orb},
          {"closure_min_keyframes", m.closure_min_keyframes},
          {"closure_max_sigma", m.closure_max_sigma},
          {"closure_min_corner_sigma_px", m.closure_min_corner_sigma_px},
          {"reanchoring", m.reanchoring},
          {"reanchor_min_discrepancy", m.reanchor_min_discrepancy},
          {"reanchor_min_sigmas", m.reanchor_min_sigmas},
          {"reanchor_min_depth_ratio", m.reanchor_min_depth_ratio},
          {"reanchor_max_depth_ratio", m.reanchor_max_depth_ratio},
          {"reanchor_min_positive_depth", m.reanchor_min_positive_depth},
          {"reanchor_max_rms_increase_px", m.reanchor_max_rms_increase_px},
          {"reanchor_rms_ceiling_px", m.reanchor_rms_ceiling_px},
          {"transition_map_after_s", m.transition_map_after_s}};
}

void ReadMetric(const nlohmann::json& json, MetricOptions* m) {
  JsonFields f(json, "metric");
  f.Get("enabled", &m->enabled);
  f.Get("seed_max_rms_px", &m->seed_max_rms_px);
  f.Get("seed_min_side_px", &m->seed_min_side_px);
  f.Get("max_marker_rms_px", &m->max_marker_rms_px);
  f.Get("subset_veto_jump_m", &m->subset_veto_jump_m);
  f.Get("subset_veto_min_unexplained", &m->subset_veto_min_unexplained);
  f.Get("anchor_override_max_gap_s", &m->anchor_override_max_gap_s);
  f.Get("marker_sigma_px", &m->marker_sigma_px);
  f.Get("marker_huber_px", &m->marker_huber_px);
  f.Get("assist_weight", &m->assist_weight);
  f.Get("scale_min_observations", &m->scale_min_observations);
  f.Get("scale_min_keyframes", &m->scale_min_keyframes);
  f.Get("scale_min_translation_m", &m->scale_min_translation_m);
  f.Get("scale_max_residual_ratio", &m->scale_max_residual_ratio);
  f.Get("registration_min_keyframes", &m->registration_min_keyframes);
  f.Get("registration_min_baseline_m", &m->registration_min_baseline_m);
  f.Get("registration_max_disagreement_m", &m->registration_max_disagreement_m);
  f.Get("registration_max_disagreement_deg", &m->registration_max_disagreement_deg);
  f.Get("seeded_keyframe_baseline_ratio", &m->seeded_keyframe_baseline_ratio);
  f.Get("marker_keyframe_baseline_ratio", &m->marker_keyframe_baseline_ratio);
  f.Get("seed_max_rotation_disagreement_deg", &m->seed_max_rotation_disagreement_deg);
  f.Get("seed_max_direction_disagreement_deg", &m->seed_max_direction_disagreement_deg);
  f.Get("min_map_points_for_orb", &m->min_map_points_for_orb);
  f.Get("closure_min_keyframes", &m->closure_min_keyframes);
  f.Get("closure_max_sigma", &m->closure_max_sigma);
  f.Get("closure_min_corner_sigma_px", &m->closure_min_corner_sigma_px);
  f.Get("reanchoring", &m->reanchoring);
  f.Get("reanchor_min_discrepancy", &m->reanchor_min_discrepancy);
  f.Get("reanchor_min_sigmas", &m->reanchor_min_sigmas);
  f.Get("reanchor_min_depth_ratio", &m->reanchor_min_depth_ratio);
  f.Get("reanchor_max_depth_ratio", &m->reanchor_max_depth_ratio);
  f.Get("reanchor_min_positive_depth", &m->reanchor_min_positive_depth);
  f.Get("reanchor_max_rms_increase_px", &m->reanchor_max_rms_increase_px);
  f.Get("reanchor_rms_ceiling_px", &m->reanchor_rms_ceiling_px);
  f.Get("transition_map_after_s", &m->transition_map_after_s);
  f.Finish();
  if (!(m->marker_sigma_px > 0) || !(m->marker_huber_px > 0) || !(m->max_marker_rms_px > 0))
    throw ConfigError("metric: marker_sigma_px, marker_huber_px and max_marker_rms_px must be positive");
  if (m->assist_weight < 0 || m->assist_weight > 1) throw ConfigError("metric.assist_weight must be in [0, 1]");
  if (m->scale_min_keyframes < 2 || m->registration_min_keyframes < 1)
    throw ConfigError("metric: scale_min_keyframes must be >= 2 and registration_min_keyframes >= 1");
  if (!(m->transition_map_after_s > 0)) throw ConfigError("metric.transition_map_after_s must be positive");
  if (!(m->anchor_override_max_gap_s >= 0)) throw ConfigError("metric.anchor_override_max_gap_s must be >= 0");
  if (m->closure_min_keyframes < 2) throw ConfigError("metric.closure_min_keyframes must be >= 2");
  if (!(m->closure_max_sigma > 0) || !(m->closure_min_corner_sigma_px > 0))
    throw ConfigError("metric: closure_max_sigma and closure_min_corner_sigma_px must be positive");
  if (!(m->reanchor_min_depth_ratio > 0 && m->reanchor_min_depth_ratio <= 1 && m->reanchor_max_depth_ratio >= 1))
    throw ConfigError("metric: reanchor_min_depth_ratio must be in (0, 1] and reanchor_max_depth_ratio >= 1");
  if (!(m->reanchor_min_positive_depth >= 0 && m->reanchor_min_positive_depth <= 1))
    throw ConfigError("metric.reanchor_min_positive_depth must be in [0, 1]");
  if (!(m->reanchor_max_rms_increase_px >= 0) || !(m->reanchor_rms_ceiling_px > 0))
    throw ConfigError("metric: reanchor_max_rms_increase_px must be >= 0 and reanchor_rms_ceiling_px positive");
}

}  // namespace

RunConfig RunConfig::FromJson(const nlohmann::json& json) {
  RunConfig config;
  JsonFields f(json, "config");
  std::string schema;
  f.Get("schema", &schema);
  if (!schema.empty() && schema != "monotag.config/1") throw ConfigError("config.schema must be 'monotag.config/1'");
  f.Get("mode", &config.mode);
  f.Get("detector", &config.detector);
  f.Get("threads", &config.threads);
  if (const auto* a = f.Child("admission")) ReadAdmission(*a, &config.admission);
  if (const auto* r = f.Child("marker_map")) ReadReconstruction(*r, &config.reconstruction);
  if (const auto* t = f.Child("tracker")) ReadTracker(*t, &config.tracker);
  if (const auto* m = f.Child("metric")) ReadMetric(*m, &config.metric);
  if (const auto* o = f.Child("output")) {
    JsonFields output(*o, "output");
    output.Get("arbitrary_scale", &config.publish_arbitrary_scale);
    output.Finish();
  }
  // Every detector section may be present (a profile can tune several); the chosen one is used.
  for (const char* section : {"aruco", "apriltag", "plugin"}) {
    if (const auto* d = f.Child(section)) {
      if (!d->is_object()) throw ConfigError(std::string("config.") + section + ": expected an object");
      if (DetectorSection(config.detector) == section) config.detector_config = *d;
    }
  }
  f.Finish();
  if (config.mode != "full" && config.mode != "markers" && config.mode != "orb")
    throw ConfigError("config.mode: '" + config.mode + "' is not one of full, markers, orb");
  if (config.threads < 1 || config.threads > 64) throw ConfigError("config.threads must be in [1, 64]");
  // Ceres' multi-threaded Schur elimination sums in a varying order (last-digit differences
  // between identical runs): the bundle stays single-threaded so outputs are byte-stable.
  config.reconstruction.bundle.num_threads = 1;
  // The thread budget. One thread: everything inline. From two on, the front end runs ahead
  // on its own thread beside the tracker. In mode orb it only reads and extracts, lighter
  // than the tracker, so ORB's pyramid gets only the threads beyond those two (its helper
  // thread beside both cost up to 14 % on a quiet 2-core VM); with marker detection the
  // front end is as heavy as the tracker and keeps the helper (without it the tracker
  // waits: desk_loop full 8.6-8.9 s -> 9.1 s).
  if (config.threads == 1) {
    config.tracker.orb.num_threads = 1;
  } else if (config.mode == "orb") {
    config.tracker.orb.num_threads = std::max(1, config.threads - 2);
  }
  return config;
}

nlohmann::json RunConfig::ToJson() const {
  nlohmann::json json = {{"schema", "monotag.config/1"},
                         {"mode", mode},
                         {"detector", detector},
                         {"threads", threads},
                         {"admission", AdmissionJson(admission)},
                         {"marker_map", ReconstructionJson(reconstruction)},
                         {"tracker", TrackerJson(tracker)},
                         {"metric", MetricJson(metric)},
                         {"output", {{"arbitrary_scale", publish_arbitrary_scale}}}};
  // The detector's effective section, its defaults included.
  json[DetectorSection(detector)] = CreateMarkerDetector(detector, detector_config)->config();
  return json;
}

RunConfig LoadRunConfig(const std::string& profile_path, const std::vector<std::string>& sets, const std::string& mode,
                        const std::string& detector, int threads) {
  nlohmann::json json = nlohmann::json::object();
  if (!profile_path.empty()) {
    try {
      json = nlohmann::json::parse(ReadTextFile(profile_path));
    } catch (const nlohmann::json::parse_error& error) {
      throw ConfigError("config '" + profile_path + "' is not valid JSON: " + error.what());
    }
  }
  if (!mode.empty()) json["mode"] = mode;
  if (!detector.empty()) json["detector"] = detector;
  if (threads > 0) json["threads"] = threads;
  ApplyOverrides(&json, sets);
  return RunConfig::FromJson(json);
}

}  // namespace monotag::cli
