#pragma once
// Marker-only metric reconstruction (`monotag run --mode markers`):
//  1. pairwise marker-from-marker poses from frames where both are admitted and resolved,
//     each pair's consensus by agreement voting;
//  2. a spanning tree by support; its connected components are the maps (marker groups
//     that are never co-visible end up in separate maps);
//  3. per frame, a joint PnP over the map's admitted markers, RANSAC over markers and their
//     IPPE branches: the layout resolves branches that one marker alone cannot;
//  4. a Ceres bundle adjustment over marker and camera poses (sides fixed, root fixed);
//     the members of a declared rigid board share one pose parameter and keep their layout;
//  5. final per-frame poses; frames without enough evidence stay invalid, with a reason.

#include <map>
#include <string>
#include <vector>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/core/camera.h"
#include "monotag/core/option_list.h"
#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/frontend/marker_config.h"
#include "monotag/tracker/map_events.h"

namespace monotag {

struct FrameMarkers {
  int64_t frame = 0;
  TimestampNs timestamp_ns = 0;
  std::vector<AdmittedMarker> markers;  // static markers of this frame (accepted or not)
};

struct MarkerReconstructionOptions {
  int min_pair_support = 3;        // agreeing co-visible frames to connect two markers
  double pair_agreement_deg = 3.0;
  double pair_agreement_m = 0.01;
  double inlier_rms_px = 3.0;      // a marker agrees with a camera pose within this RMS
  double max_frame_rms_px = 2.5;   // a published pose explains its markers this well
  // Subset-switch veto (docs/method.md): a pose that jumps more than this from the previous
  // frame's pose while leaving subset_veto_min_unexplained of >= 3 visible admitted markers
  // of its map unexplained is a different subset's story, not motion.
  double subset_veto_jump_m = 0.05;
  int subset_veto_min_unexplained = 2;
  // A marker whose views put it at a side this fraction off its declared one, against
  // most of the markers it is seen with, is left out of the layout (a wrong side_m).
  double max_side_disagreement = 0.15;
  MarkerBundleOptions bundle;
};

// Config section `marker_map` (mode markers).
template <typename V>
void DeclareFields(V& v, MarkerReconstructionOptions& o) {
  v.Field("min_pair_support", o.min_pair_support, AtLeast(1), "frames",
          "agreeing co-visible frames that connect two markers");
  v.Field("pair_agreement_deg", o.pair_agreement_deg, Positive(), "deg",
          "marker-from-marker votes agree within this rotation ...");
  v.Field("pair_agreement_m", o.pair_agreement_m, Positive(), "m", "... and this translation");
  v.Field("inlier_rms_px", o.inlier_rms_px, Positive(), "px",
          "a marker agrees with a camera pose within this corner RMS");
  v.Field("max_frame_rms_px", o.max_frame_rms_px, Positive(), "px", "a published pose explains its markers this well");
  v.Field("subset_veto_jump_m", o.subset_veto_jump_m, Positive(), "m",
          "a pose jumping more than this from the previous one ...");
  v.Field("subset_veto_min_unexplained", o.subset_veto_min_unexplained, AtLeast(1), "markers",
          "... leaving this many of >= 3 visible markers unexplained is vetoed");
  v.Field("max_side_disagreement", o.max_side_disagreement, Positive(), "",
          "a marker whose views measure its side this fraction off the declared one is left out");
  v.Field("ba_sigma_px", o.bundle.sigma_px, Positive(), "px", "corner noise of the layout bundle adjustment");
  v.Field("ba_huber_px", o.bundle.huber_px, Positive(), "px", "robust loss threshold of the layout bundle adjustment");
  v.Field("ba_max_iterations", o.bundle.max_iterations, AtLeast(0), "",
          "solver iterations of the layout bundle adjustment");
}

struct ReconstructedMap {
  std::string map_id;
  int root_marker = -1;
  std::map<int, Rigid3d> world_from_marker;
  std::map<int, double> side_m;
  std::map<int, int> observations;  // inlier observations per marker
};

struct FramePoseResult {
  bool valid = false;
  int map = -1;
  Rigid3d world_from_camera;
  double rms_px = 0.0;                // over the markers used
  double max_marker_rms_px = 0.0;
  std::vector<int> marker_ids;        // markers that support the pose
  std::string reason = "no_markers";  // why invalid, or "ok"
};

// A marker left out because its declared side contradicts its co-visible markers.
struct SideContradiction {
  int id = -1;
  double declared_side_m = 0.0;
  double measured_side_m = 0.0;  // at the scale of the markers it was measured against
  std::vector<int> against;      // the markers whose geometry contradicts it
};

struct MarkerReconstruction {
  std::vector<ReconstructedMap> maps;
  std::vector<SideContradiction> side_contradictions;
  std::vector<FramePoseResult> frames;  // one per input FrameMarkers, same order
  std::vector<MapEvent> events;
  MarkerBundleSummary bundle;
  int map_revision = 0;
};

MarkerReconstruction ReconstructFromMarkers(const Camera& camera, const std::vector<FrameMarkers>& frames,
                                            const MarkerReconstructionOptions& options,
                                            const std::vector<RigidMarkerGroup>& boards = {});

}  // namespace monotag
