#pragma once
// The `fast` pipeline of the aruco plugin, after the ArUco3 idea (segment a reduced image,
// decode and refine in the original one) but with every full-resolution step limited to
// the candidates: quads are found on one adaptive threshold of an image scaled to about
// `segmentation_width` pixels across, their cells are sampled in the full-resolution image
// through the quad's homography, decoded with OpenCV's dictionary, and their corners are
// refined by the edge-line fit. OpenCV's own ArUco3 mode thresholds at three window sizes
// and warps every candidate, which at 1920x1080 costs as much as the default detector
// (benchmarks/RESULTS.md).

#include <opencv2/aruco.hpp>

#include <vector>

#include "monotag/core/image.h"
#include "monotag/frontend/marker_detector.h"

namespace monotag {

struct FastSquareOptions {
  int segmentation_width = 960;       // images wider than this are reduced to it for the quad search
  // Adaptive-threshold window in full-resolution pixels (3 segmentation pixels at half size);
  // 3 px at full resolution lost a blurred real marker (tests/plugins).
  int threshold_window = 5;
  double threshold_offset = 7;        // gray levels below the local mean that count as dark
  double min_marker_perimeter_rate = 0.03;  // of the larger image side, as OpenCV's parameter
  double error_correction_rate = 0.6;
  double max_border_error_rate = 0.35;  // of markerSize^2 border cells allowed to read white, as OpenCV
  int max_border_errors_to_retry = 2;  // an undecoded quad with a border this dark is refined and read again
  double min_contrast = 20;           // gray levels between the dark and light cells
  bool edge_fit = true;               // refine the corners by the edge-line fit
  // A lighter fit than the default detector's (3 iterations, 60 profiles, 0.05 px): on the
  // 1920x1080 benchmark renders 0.52 instead of 2.2 ms/frame, corners 0.075 instead of
  // 0.081 px RMS from the truth.
  int edge_fit_iterations = 2;
  int edge_fit_profiles = 24;
  double edge_fit_step_px = 0.1;
};

// Buffers kept between frames: fresh half-megabyte images and thousands of outline vectors
// would cost page faults and allocations every frame.
struct FastSquareWorkspace {
  cv::Mat reduced, dark, labels, stats, centroids;
  std::vector<std::vector<cv::Point>> outlines;
};

// Markers found in `gray` (corners in the canonical order and pixel convention of
// docs/conventions.md; with edge_fit, refined, and a marker whose fit fails is not reported),
// unsorted.
std::vector<MarkerDetection> DetectSquaresFast(const Image& gray, const cv::aruco::Dictionary& dictionary,
                                               const FastSquareOptions& options, FastSquareWorkspace* workspace);

}  // namespace monotag
