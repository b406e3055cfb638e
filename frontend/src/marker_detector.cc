#include "monotag/frontend/marker_detector.h"

#include <algorithm>

namespace monotag {

void SortDetections(std::vector<MarkerDetection>* detections) {
  std::stable_sort(detections->begin(), detections->end(), [](const MarkerDetection& a, const MarkerDetection& b) {
    if (a.id != b.id) return a.id < b.id;
    if (a.corners_px[0].x() != b.corners_px[0].x()) return a.corners_px[0].x() < b.corners_px[0].x();
    return a.corners_px[0].y() < b.corners_px[0].y();
  });
}

}  // namespace monotag
