#pragma once
// The options of the SLAM tracker, in one public header: every part of the tracker keeps
// its rules here, so that the tracker's own headers stay private to the module. Config
// sections `tracker` and `metric` are declared by the DeclareFields lists below
// (core/option_list.h).

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/backend/point_bundle_adjustment.h"
#include "monotag/core/option_list.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/frontend/orb_matcher.h"
#include "monotag/tracker/place_recognition.h"

namespace monotag {

struct TwoViewOptions {
  int min_points = 50;            // triangulated points passing every check
  double min_parallax_deg = 1.0;  // parallax of the min_points-th best point
  double max_reprojection_px = 2.0;
  double ransac_threshold_px = 1.0;
  double homography_ratio = 0.45;  // choose H when its share of the support exceeds this
};

struct FrameTrackingOptions {
  double search_radius_px = 15.0;  // at octave 0, around the predicted projection
  double scale_factor = 1.2;
  int min_octave = 0;  // the extractor's first pyramid level for this camera (set by the tracker)
  int min_inliers = 30;
  int rounds = 4;
  double chi2_threshold = 5.991;
};

struct TriangulationOptions {
  // ORB-SLAM's strict ratio for new points: along an epipolar line in a repetitive texture a
  // looser ratio admits wrong matches, which become points at wrong depths.
  EpipolarMatchOptions matching{0.004, 50, 0.6};
  double max_scale_inconsistency = 1.8;  // distance ratio of the two views against their octaves
  int orientation_bins = 30;             // matches outside the three main rotation bins go
  double min_parallax_deg = 1.0;
  double min_baseline_depth_ratio = 0.01;  // keyframe pairs closer than this skip
  double max_reprojection_chi2 = 5.991;
  double scale_factor = 1.2;
};

struct PointCullingOptions {
  double min_found_ratio = 0.25;  // matched / predicted in view
  int min_observations = 3;       // keyframes, once `settle_keyframes` have followed its creation
  int settle_keyframes = 2;
  int recent_keyframes = 3;       // older points have proven themselves and are kept
};

struct KeyFrameCullingOptions {
  double redundancy = 0.9;  // fraction of its points seen elsewhere
  int observers = 3;        // other keyframes, at the same or a finer scale
};

struct LocalBundleOptions {
  PointBundleOptions bundle;
  MarkerBundleOptions markers;    // corner sigma and Huber (metric maps)
  double chi2_threshold = 5.991;  // observations above it are removed afterwards
  double max_marker_rms_px = 7.5; // marker observations above it leave their keyframe
  int temporal_neighbours = 4;    // metric maps: previous keyframes joining the window
  int max_local_keyframes = 10;   // the new keyframe and its most covisible ones are free
};

struct PointFusionOptions {
  int neighbours = 10;         // the new keyframe's most covisible keyframes ...
  int second_neighbours = 5;   // ... and each one's most covisible
  double chi2_threshold = 5.991;  // reprojection against the keypoint, octave sigma
  int max_distance = 50;          // of 256 bits
  int octave_tolerance = 1;
  double scale_factor = 1.2;
  int min_octave = 0;  // the extractor's first pyramid level for this camera (set by the tracker)
};

struct AnchorMergeOptions {
  int min_keyframes = 3;        // of the current map observing the common anchor ...
  double min_span_s = 0.1;      // ... over at least this time ...
  double max_rms_px = 3.0;      // ... each explained within this corner RMS
};

struct LoopOptions {
  bool enabled = true;
  int min_keyframe_gap = 15;      // candidates are at least this many keyframes older
  // Candidates score at least this fraction of the least similar covisible keyframe.
  double place_score_ratio = 1.0;
  int place_reference_weight = 30;  // covisible keyframes sharing this many points set the bar
  int max_candidates = 3;
  // Candidates consistent with those of this many previous keyframes in a row; a candidate's
  // neighbourhood is itself and the keyframes sharing `consistency_group_weight` points with
  // it. ORB-SLAM asks for 3; at a keyframe per 8 frames or faster, 2 is a revisit seen for
  // about half a second (3 put room_loop's closure on its last keyframe).
  int min_consistency = 2;
  int consistency_group_weight = 15;
  int min_matches = 50;           // descriptor matches between the two keyframes' points
  int min_inliers = 40;           // RANSAC inliers (both reprojections within chi2 9.21)
  int ransac_iterations = 300;
  int min_projection_matches = 80;  // the loop neighbourhood seen from the corrected pose
  int covisibility_edge_weight = 100;
  // Marker-assisted loops (metric maps): a keyframe that sees a registered anchor again,
  // away from every keyframe that saw it before, closes a loop onto the anchor's pose when
  // its ORB pose misses the anchor by more than this (camera centre).
  bool markers = true;
  double marker_min_correction_m = 0.005;
};

// Every rule a named field with the default of docs/method.md.
struct MetricOptions {
  bool enabled = true;               // false: static markers are ignored (ORB only)
  double seed_max_rms_px = 1.0;      // a strong anchor observation may seed a metric map
  double seed_min_side_px = 20.0;
  double max_marker_rms_px = 2.5;    // a marker-supported pose explains its markers within it
  // Subset-switch veto: a marker-only pose explaining >= 2 fewer of >= 3 visible anchors and
  // jumping more than this from the prediction is refused.
  double subset_veto_jump_m = 0.05;
  int subset_veto_min_unexplained = 2;
  // Anchors that explained the pose this recently may overrule an ORB pose most of them
  // contradict (a moving or bent scene, a wrong motion model). Anchors seen again after
  // longer (a revisit) contradict a drifted map instead: loop closure corrects that.
  double anchor_override_max_gap_s = 1.0;
  double marker_sigma_px = 0.5;
  double marker_huber_px = 2.0;
  double assist_weight = 0.05;       // quality-rejected neighbours: low-weight corners only
  int scale_min_observations = 8;    // scale proposal: reliable observations ...
  int scale_min_keyframes = 3;       // ... across keyframes ...
  double scale_min_translation_m = 0.04;  // ... and marker-estimated camera translation
  double scale_max_residual_ratio = 0.1;  // alignment RMS / that translation
  int registration_min_keyframes = 2;
  double registration_min_baseline_m = 0.02;
  double registration_max_disagreement_m = 0.02;  // plus 3 % of the viewing distance
  double registration_max_disagreement_deg = 5.0;
  // Candidates seen beside registered anchors also register from a corners-only solve of
  // the keyframes that see both (registered anchors fixed; those keyframes and the
  // candidates free), so that a board of unsurveyed markers becomes a map without waiting
  // for the ORB structure to place every keyframe within a few pixels of the markers. The
  // solve must explain every corner it holds within 2 x max_marker_rms_px and leave each
  // keyframe within the registration disagreement of its map pose.
  bool register_from_marker_poses = true;
  // A candidate whose views put it at a side this fraction off its declared one (and five
  // standard deviations off) contradicts the map's scale: a wrong side_m in markers.json.
  double max_side_disagreement = 0.15;
  // Before ORB points exist (a marker-seeded map): two-view structure is tried once the
  // camera moved by this fraction of its distance to the markers (the two-view checks then
  // decide whether the parallax suffices).
  double seeded_keyframe_baseline_ratio = 0.02;
  // While two-view structure keeps failing: a marker-only keyframe after this fraction.
  double marker_keyframe_baseline_ratio = 0.1;
  // The two-view motion must agree with the marker-measured one (rotation, direction).
  double seed_max_rotation_disagreement_deg = 2.0;
  double seed_max_direction_disagreement_deg = 20.0;
  int min_map_points_for_orb = 50;
  // Interval closure at an anchor B first seen apart from the registered ones: B's views
  // measure the map's scale around B once they span this many keyframes, the translation
  // and observations of the scale proposal above, and a standard deviation this small
  // relative to the scale (from the views' corner noise, pooled from their fit RMS but taken
  // as at least the floor).
  int closure_min_keyframes = 2;
  double closure_max_sigma = 0.01;
  double closure_min_corner_sigma_px = 0.1;
  // Re-anchoring: the B-region scale is corrected over the interval A -> B only when it
  // differs from 1 by more than 3 % and more than 3 standard deviations (false: measured
  // and reported, never applied).
  bool reanchoring = true;
  double reanchor_min_discrepancy = 0.03;
  double reanchor_min_sigmas = 3.0;
  // Commit gates of a correction (after its joint bundle adjustment): the B region's median
  // point depth changes by a ratio within these bounds, this fraction of the observations
  // stays in front of the cameras, and the background reprojection RMS grows by at most
  // this much (and stays under the ceiling when it was under it).
  double reanchor_min_depth_ratio = 0.8;
  double reanchor_max_depth_ratio = 1.25;
  double reanchor_min_positive_depth = 0.98;
  double reanchor_max_rms_increase_px = 0.5;
  double reanchor_rms_ceiling_px = 3.0;
  // Transition map: strong anchor evidence this long in an arbitrary-scale map that still
  // cannot be metricised starts a separate marker-seeded map (the arbitrary one is kept).
  double transition_map_after_s = 2.0;
  // The final pass: a frame left without a metric pose (untracked, or in a map that never
  // became metric) whose registered anchors of the final metric map give a marker-only pose
  // under the tracking rules gets it (recovered, method anchor-pose).
  bool recover_from_anchors = true;
};

// Config section `metric` (mode full): the rules that give and keep the metric scale.
template <typename V>
void DeclareFields(V& v, MetricOptions& o) {
  v.Field("enabled", o.enabled, AnyValue(), "", "false: static markers are ignored (ORB only)");
  v.Field("seed_max_rms_px", o.seed_max_rms_px, Positive(), "px",
          "a marker seeding a metric map has at most this corner RMS ...");
  v.Field("seed_min_side_px", o.seed_min_side_px, AtLeast(0), "px", "... and sides at least this long");
  v.Field("max_marker_rms_px", o.max_marker_rms_px, Positive(), "px",
          "a marker-supported pose explains its anchors within this RMS");
  v.Field("subset_veto_jump_m", o.subset_veto_jump_m, Positive(), "m",
          "a marker-only pose jumping more than this from the prediction ...");
  v.Field("subset_veto_min_unexplained", o.subset_veto_min_unexplained, AtLeast(1), "anchors",
          "... explaining this many fewer of >= 3 visible anchors is vetoed");
  v.Field("anchor_override_max_gap_s", o.anchor_override_max_gap_s, AtLeast(0), "s",
          "anchors that supported the pose this recently overrule ORB");
  v.Field("marker_sigma_px", o.marker_sigma_px, Positive(), "px", "corner noise of the marker factors");
  v.Field("marker_huber_px", o.marker_huber_px, Positive(), "px", "robust loss threshold of the marker factors");
  v.Field("assist_weight", o.assist_weight, Between(0, 1), "",
          "weight of assist-only corners (quality-rejected neighbours)");
  v.Field("scale_min_observations", o.scale_min_observations, AtLeast(1), "observations",
          "metricisation: resolved anchor observations, at least ...");
  v.Field("scale_min_keyframes", o.scale_min_keyframes, AtLeast(2), "keyframes", "... over this many keyframes ...");
  v.Field("scale_min_translation_m", o.scale_min_translation_m, AtLeast(0), "m",
          "... with this much marker-estimated camera travel");
  v.Field("scale_max_residual_ratio", o.scale_max_residual_ratio, Positive(), "",
          "metricisation: alignment RMS / travel, at most");
  v.Field("registration_min_keyframes", o.registration_min_keyframes, AtLeast(1), "keyframes",
          "a new anchor registers once seen from this many keyframes ...");
  v.Field("register_from_marker_poses", o.register_from_marker_poses, AnyValue(), "",
          "candidates beside registered anchors also register from a corners-only solve of their keyframes");
  v.Field("registration_min_baseline_m", o.registration_min_baseline_m, AtLeast(0), "m", "... over this baseline ...");
  v.Field("registration_max_disagreement_m", o.registration_max_disagreement_m, Positive(), "m",
          "... agreeing within this (plus 3 % of the distance) ...");
  v.Field("registration_max_disagreement_deg", o.registration_max_disagreement_deg, Positive(), "deg",
          "... and this rotation");
  v.Field("max_side_disagreement", o.max_side_disagreement, Positive(), "",
          "a candidate whose views measure its side this fraction off the declared one is refused");
  v.Field("seeded_keyframe_baseline_ratio", o.seeded_keyframe_baseline_ratio, Positive(), "",
          "marker-seeded map: two-view structure tried after this travel / distance");
  v.Field("marker_keyframe_baseline_ratio", o.marker_keyframe_baseline_ratio, Positive(), "",
          "marker-seeded map: a marker-only keyframe after this travel / distance");
  v.Field("seed_max_rotation_disagreement_deg", o.seed_max_rotation_disagreement_deg, Positive(), "deg",
          "two-view rotation agrees with the markers' within this ...");
  v.Field("seed_max_direction_disagreement_deg", o.seed_max_direction_disagreement_deg, Positive(), "deg",
          "... and its translation direction within this");
  v.Field("min_map_points_for_orb", o.min_map_points_for_orb, AtLeast(0), "points",
          "ORB tracking of a marker-seeded map starts with this many points");
  v.Field("closure_min_keyframes", o.closure_min_keyframes, AtLeast(2), "keyframes",
          "interval closure: views of the new anchor span this many keyframes");
  v.Field("closure_max_sigma", o.closure_max_sigma, Positive(), "",
          "interval closure: scale standard deviation, at most (relative)");
  v.Field("closure_min_corner_sigma_px", o.closure_min_corner_sigma_px, Positive(), "px",
          "interval closure: floor of the pooled corner noise");
  v.Field("reanchoring", o.reanchoring, AnyValue(), "",
          "false: interval scale is measured and reported, never applied");
  v.Field("reanchor_min_discrepancy", o.reanchor_min_discrepancy, AtLeast(0), "",
          "re-anchor when the scale differs from 1 by more than this ...");
  v.Field("reanchor_min_sigmas", o.reanchor_min_sigmas, AtLeast(0), "sigma",
          "... and by more than this many standard deviations");
  v.Field("reanchor_min_depth_ratio", o.reanchor_min_depth_ratio, AboveUpTo(0, 1), "",
          "commit gate: median depth ratio of the corrected region, at least ...");
  v.Field("reanchor_max_depth_ratio", o.reanchor_max_depth_ratio, AtLeast(1), "", "... and at most");
  v.Field("reanchor_min_positive_depth", o.reanchor_min_positive_depth, Between(0, 1), "",
          "commit gate: share of observations in front of the cameras");
  v.Field("reanchor_max_rms_increase_px", o.reanchor_max_rms_increase_px, AtLeast(0), "px",
          "commit gate: background RMS may grow by this much ...");
  v.Field("reanchor_rms_ceiling_px", o.reanchor_rms_ceiling_px, Positive(), "px",
          "... and stays under this when it was under it");
  v.Field("recover_from_anchors", o.recover_from_anchors, AnyValue(), "",
          "final pass: frames without a metric pose get one from the final map's registered anchors");
  v.Field("transition_map_after_s", o.transition_map_after_s, Positive(), "s",
          "an arbitrary map seeing anchors this long starts a metric one");
}

// Retrospective recovery (a final pass that reads the final Atlas without changing its
// structure): frames before the first localisation (prefix) and in short gaps between
// localised frames of one map are localised by ORB matching to the final map and PnP.
struct RecoveryOptions {
  bool enabled = true;
  double prefix_max_s = 10.0;    // prefix frames at most this long before the first localisation
  double short_gap_max_s = 1.5;  // a gap between localised frames of one map this long at most
  int min_inliers = 30;
  double max_rms_px = 3.0;
  int min_grid_cells = 4;  // inliers spread over at least this many cells of a 4x4 image grid
  // A keyframe's EPnP consensus that lets a gap frame be tracked against its local map, whose
  // result the gates above then judge. Lower than the forward relocalisation's 30: a frame of
  // a fast turn matches 40-50 of a keyframe's descriptors and 27-33 of them agree, while
  // tracking from that pose finds 250 inliers.
  int search_consensus = 15;
};

template <typename V>
void DeclareFields(V& v, RecoveryOptions& o) {
  v.Field("enabled", o.enabled, AnyValue(), "", "localise frames before the first localisation and in short gaps");
  v.Field("prefix_max_s", o.prefix_max_s, AtLeast(0), "s", "prefix frames at most this long before the first pose");
  v.Field("short_gap_max_s", o.short_gap_max_s, AtLeast(0), "s", "gaps within one map at most this long");
  v.Field("min_inliers", o.min_inliers, AtLeast(6), "inliers", "a recovered pose needs this many PnP inliers ...");
  v.Field("max_rms_px", o.max_rms_px, Positive(), "px", "... a reprojection RMS at most this ...");
  v.Field("min_grid_cells", o.min_grid_cells, Between(1, 16), "cells", "... and inliers in this many cells of a 4x4 grid");
  v.Field("search_consensus", o.search_consensus, AtLeast(6), "inliers",
          "a keyframe's PnP RANSAC consensus that lets a frame be tracked against its local map");
}

struct MonocularTrackerOptions {
  OrbOptions orb;
  TwoViewOptions initialization;
  FrameTrackingOptions tracking;
  TriangulationOptions triangulation;
  LocalBundleOptions local_bundle;
  int min_initialization_matches = 100;
  int max_initialization_gap = 40;  // frames between the initialisation reference and now
  int keyframe_interval = 8;        // frames ...
  // ... and at least this long since the last keyframe: at 90 fps 8 frames are a tenth of a
  // second, and keyframes that close only repeat each other (and the local BA with them).
  double keyframe_min_interval_s = 0.25;
  double keyframe_inlier_ratio = 0.7;  // of the reference keyframe's tracked points
  // A revisit: more than this share of the frame's inliers are points that keyframes made
  // `keyframe_revisit_age_s` or longer before see (1: never). The map already holds the
  // view: the reference keyframe (the local map's centre) becomes the one sharing the most
  // tracked points, and scheduled keyframes come at most every `keyframe_revisit_interval_s`
  // (the inlier-ratio and weak-tracking rules still add them where the old map thins out).
  // Without it every lap of a long recording adds keyframes and duplicate points along the
  // same path, and the cost per frame grows with the laps.
  double keyframe_revisit_share = 0.8;
  double keyframe_revisit_age_s = 5.0;
  double keyframe_revisit_interval_s = 1.0;
  // Weak tracking (fewer inliers than this) takes a keyframe after `weak_keyframe_interval`
  // frames: in a fast turn towards unmapped space the map must grow before the old points
  // leave the view (ORB-SLAM's weak-tracking keyframe rule); not every frame, whose tiny
  // baselines would triangulate badly.
  int keyframe_min_inliers = 80;
  int weak_keyframe_interval = 3;
  double weak_keyframe_min_interval_s = 0.09;  // and this long, as for keyframe_interval
  int triangulation_neighbours = 6;
  int max_lost_frames = 15;         // then the next initialisation starts a new map
  bool cull_points = true;          // CullRecentMapPoints at every keyframe
  PointCullingOptions point_culling;
  // FuseNewPoints after every keyframe's triangulation. Off by default: it keeps a long
  // ORB-only recording's map small and its tracking steadier, but the metric (full) runs
  // measured less accurate with it (benchmarks/RESULTS.md, "Long recordings").
  bool fuse_points = false;
  PointFusionOptions point_fusion;
  bool cull_keyframes = true;       // CullRedundantKeyFrames after every local BA
  KeyFrameCullingOptions keyframe_culling;
  bool merge_maps = true;           // a map seen again from another one merges into it
  bool merge_by_place = true;       // false: only common anchors merge (metric maps)
  double merge_max_anchor_disagreement_m = 0.05;  // between anchors registered in both
  // A map without metric scale whose keyframe a metric map places (relocalisation against
  // its keyframes) merges through that frame when their keypoint-to-keypoint matches are too
  // few for the place check: the metric map's pose of the frame, and the scale from the
  // depths of the points both maps see through the same keypoints. Without markers (mode
  // orb) no map is metric, and a newer map joins an older one this way.
  bool merge_by_frame = true;
  int merge_frame_min_inliers = 100;      // the metric map's inliers on the frame ...
  // ... and this many times those the map tracks it with: a map that tracks well holds the
  // points for the place check, whose projection step ties the two maps far more tightly
  // (room_walk seeds 1, 2, 4, 5: merged one keyframe earlier through the frame, 1-16 mm worse).
  double merge_frame_min_inlier_ratio = 2.0;
  int merge_frame_min_depth_pairs = 20;   // keypoints with a point in both maps, depths agreeing
  double merge_frame_depth_tolerance = 0.15;  // a pair's depth ratio within this of the median
  AnchorMergeOptions anchor_merge;
  int relocalization_keyframes = 10;   // most recent keyframes tried after a loss
  int relocalization_places = 5;       // then the best place-recognition candidates
  int relocalization_other_map_places = 3;  // per other map of the Atlas, when lost there too
  int min_relocalization_inliers = 30;
  int final_bundle_iterations = 30;  // 0: no final global bundle adjustment
  bool refine_frames = true;                 // tracked frames solved again against the final map
  int refine_frames_held_points = 4'000'000;  // their evidence held at once (16 bytes a point)
  PlaceRecognitionOptions place_recognition;
  LoopOptions loop;
  MetricOptions metric;
  RecoveryOptions recovery;
};

// Config section `tracker` (modes full and orb); its `metric` part is section `metric`,
// its `recovery` part section `recovery`.
template <typename V>
void DeclareFields(V& v, MonocularTrackerOptions& o) {
  v.Field("orb_features", o.orb.num_features, AtLeast(100), "features", "ORB features extracted per frame");
  v.Field("orb_levels", o.orb.num_levels, Between(1, 16), "levels",
          "ORB pyramid levels (scale factor 1.2): the range of distances a point is matched over");
  v.Field("orb_first_level", o.orb.first_level, Between(-1, 8), "levels",
          "ORB pyramid levels skipped at full resolution; -1: as many as bring the width to 960 px");
  v.Field("keyframe_interval", o.keyframe_interval, AtLeast(1), "frames", "a keyframe at least this often ...");
  v.Field("keyframe_min_interval_s", o.keyframe_min_interval_s, AtLeast(0), "s",
          "... once this long has passed since the last one too (high frame rates)");
  v.Field("keyframe_inlier_ratio", o.keyframe_inlier_ratio, AboveUpTo(0, 1), "",
          "a keyframe when tracking falls below this share of the reference keyframe's");
  v.Field("keyframe_revisit_share", o.keyframe_revisit_share, Between(0.0, 1.0), "",
          "a revisit: more than this share of the inliers are old points (1: never) ...");
  v.Field("keyframe_revisit_age_s", o.keyframe_revisit_age_s, AtLeast(0), "s",
          "... seen by keyframes made this long before the frame");
  v.Field("keyframe_revisit_interval_s", o.keyframe_revisit_interval_s, AtLeast(0), "s",
          "on a revisit a scheduled keyframe at most this often");
  v.Field("keyframe_min_inliers", o.keyframe_min_inliers, AtLeast(0), "inliers",
          "weak tracking: fewer inliers than this ...");
  v.Field("weak_keyframe_interval", o.weak_keyframe_interval, AtLeast(1), "frames",
          "... takes a keyframe after this many frames ...");
  v.Field("weak_keyframe_min_interval_s", o.weak_keyframe_min_interval_s, AtLeast(0), "s",
          "... and this long since the last keyframe");
  v.Field("search_radius_px", o.tracking.search_radius_px, Positive(), "px",
          "projection search radius when tracking the local map");
  v.Field("min_tracking_inliers", o.tracking.min_inliers, AtLeast(6), "inliers",
          "fewer after pose-only refinement: the frame is lost");
  v.Field("min_parallax_deg", o.triangulation.min_parallax_deg, AtLeast(0), "deg",
          "a new point needs this much parallax");
  v.Field("min_baseline_depth_ratio", o.triangulation.min_baseline_depth_ratio, AtLeast(0), "",
          "a new point needs baseline / scene depth at least this");
  v.Field("local_bundle_keyframes", o.local_bundle.max_local_keyframes, AtLeast(1), "keyframes",
          "local BA: the new keyframe and its most covisible ones, this many at most, are free ...");
  v.Field("local_bundle_temporal_neighbours", o.local_bundle.temporal_neighbours, AtLeast(0), "keyframes",
          "... and, in metric maps, this many previous keyframes with them");
  v.Field("triangulation_neighbours", o.triangulation_neighbours, AtLeast(1), "keyframes",
          "covisible keyframes a new keyframe triangulates with");
  v.Field("max_lost_frames", o.max_lost_frames, AtLeast(0), "frames",
          "lost this long: the next initialisation starts a new map");
  v.Field("relocalization_keyframes", o.relocalization_keyframes, AtLeast(0), "keyframes",
          "recent keyframes tried after a loss ...");
  v.Field("relocalization_places", o.relocalization_places, AtLeast(0), "keyframes",
          "... then this many place-recognition candidates");
  v.Field("relocalization_other_map_places", o.relocalization_other_map_places, AtLeast(0), "keyframes",
          "lost: this many place-recognition candidates in each other map (0: stay in the map)");
  v.Field("final_bundle_iterations", o.final_bundle_iterations, AtLeast(0), "",
          "iterations of the final global bundle adjustment (0: none)");
  v.Field("refine_frames", o.refine_frames, AnyValue(), "",
          "after it, every tracked frame solved again against the final map from its inliers");
  v.Field("refine_frames_held_points", o.refine_frames_held_points, AtLeast(0), "points",
          "... holding at most this many inliers (16 bytes each); beyond, the oldest frames are solved early");
  v.Field("loop_closure", o.loop.enabled, AnyValue(), "", "place-recognition loop closure");
  v.Field("marker_loop_closure", o.loop.markers, AnyValue(), "", "a registered anchor seen again may close a loop");
  v.Field("marker_loop_min_correction_m", o.loop.marker_min_correction_m, AtLeast(0), "m",
          "... when the ORB pose misses the anchors' by at least this");
  v.Field("cull_points", o.cull_points, AnyValue(), "", "cull recent points that are rarely found");
  v.Field("fuse_points", o.fuse_points, AnyValue(), "", "fuse a new keyframe's points with its neighbours' duplicates");
  v.Field("cull_keyframes", o.cull_keyframes, AnyValue(), "", "cull keyframes whose points others see");
  v.Field("merge_maps", o.merge_maps, AnyValue(), "", "a map seen again from another one merges into it");
  v.Field("merge_by_place", o.merge_by_place, AnyValue(), "", "false: only common anchors merge maps");
  v.Field("anchor_merge_min_keyframes", o.anchor_merge.min_keyframes, AtLeast(1), "keyframes",
          "anchor merge: the common anchor seen in this many keyframes ...");
  v.Field("anchor_merge_min_span_s", o.anchor_merge.min_span_s, AtLeast(0), "s", "... over this time span ...");
  v.Field("anchor_merge_max_rms_px", o.anchor_merge.max_rms_px, Positive(), "px", "... with corner RMS at most this");
  v.Field("merge_max_anchor_disagreement_m", o.merge_max_anchor_disagreement_m, Positive(), "m",
          "two metric maps merge only if their common anchors agree within this");
  v.Field("merge_by_frame", o.merge_by_frame, AnyValue(), "",
          "a map without scale merges into a metric one (mode orb: an older one) that places its keyframe's frame ...");
  v.Field("merge_frame_min_inliers", o.merge_frame_min_inliers, AtLeast(6), "inliers",
          "... with this many inliers ...");
  v.Field("merge_frame_min_inlier_ratio", o.merge_frame_min_inlier_ratio, AtLeast(0), "",
          "... and this many times the inliers its own map tracks the frame with ...");
  v.Field("merge_frame_min_depth_pairs", o.merge_frame_min_depth_pairs, AtLeast(3), "points",
          "... and this many keypoints whose points in both maps agree on the scale ...");
  v.Field("merge_frame_depth_tolerance", o.merge_frame_depth_tolerance, AboveUpTo(0, 1), "",
          "... their depth ratio within this share of the median");
  v.Field("loop_min_inliers", o.loop.min_inliers, AtLeast(0), "matches", "guided matches a loop candidate needs");
  v.Field("loop_min_consistency", o.loop.min_consistency, AtLeast(0), "keyframes",
          "previous keyframes whose candidates must agree with a loop's");
}

}  // namespace monotag
