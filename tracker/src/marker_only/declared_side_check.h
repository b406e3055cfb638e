#pragma once
// Mode markers: declared sides checked against the geometry of co-visible markers before
// any layout is built. A marker declared k times too large is placed k times too far in
// every view; seen from several viewpoints together with another marker, its centre in
// that marker's frame then moves with the camera (marker_side_fit.h). A marker that
// disagrees with most of the markers it is measured against is left out of the layout.

#include <set>
#include <vector>

#include "monotag/tracker/marker_reconstruction.h"

namespace monotag {

struct DeclaredSideCheck {
  std::set<int> refused;  // markers left out of the layout
  std::vector<SideContradiction> contradictions;
  std::vector<MapEvent> events;  // one anchor_side_contradicted per refused marker
};

DeclaredSideCheck CheckDeclaredSides(const std::vector<FrameMarkers>& frames, double max_side_disagreement);

}  // namespace monotag
