#pragma once
// Descriptor matching for ORB features:
//  - brute force with a distance bound, Lowe's ratio test and a mutual-best check (the
//    initialisation and relocalisation matcher);
//  - search by projection: map points predicted in a frame are matched within a window
//    that grows with the keypoint's octave, among keypoints of nearby octaves (tracking);
//  - epipolar matching between two posed views for triangulation (local mapping).

#include <vector>

#include "monotag/core/rigid3.h"

#include "monotag/frontend/orb_extractor.h"

namespace monotag {

struct DescriptorMatch {
  int first = -1;   // index into the first set
  int second = -1;  // index into the second set
  int distance = 0;
};

struct BruteForceOptions {
  int max_distance = 50;  // of 256 bits
  double ratio = 0.8;     // best / second best
  bool mutual = true;     // also the best match from the second set back
};

// Deterministic: results sorted by `first`.
std::vector<DescriptorMatch> MatchBruteForce(const std::vector<OrbDescriptor>& first,
                                             const std::vector<OrbDescriptor>& second,
                                             const BruteForceOptions& options = {});

struct ProjectedPoint {
  Eigen::Vector2d pixel;     // predicted position in the frame
  int predicted_octave = 0;  // from the point's distance and scale-invariance range
  OrbDescriptor descriptor{};
};

struct ProjectionMatchOptions {
  double radius_px = 7.0;       // at octave 0; multiplied by scale_factor^octave
  double scale_factor = 1.2;
  int octave_tolerance = 1;     // keypoints within predicted_octave +- this
  int max_distance = 70;
  double ratio = 0.9;           // best / second best among the window's candidates
};

// Each keypoint is matched at most once (to the point with the smaller distance).
// DescriptorMatch::first = point index, second = keypoint index; sorted by first.
std::vector<DescriptorMatch> MatchByProjection(const std::vector<OrbKeypoint>& keypoints,
                                               const std::vector<OrbDescriptor>& descriptors,
                                               const std::vector<ProjectedPoint>& points,
                                               const ProjectionMatchOptions& options = {});

struct EpipolarMatchOptions {
  double max_epipolar_angle_rad = 0.004;  // about 2 px at f = 500
  int max_distance = 50;
  double ratio = 0.8;
};

// Matches between two views with known relative pose: a pair qualifies only when the
// second bearing lies on the first's epipolar plane (bearings are unit rays in each
// camera). first = index in view 1, second = index in view 2; each index used once.
std::vector<DescriptorMatch> MatchEpipolar(const std::vector<OrbDescriptor>& descriptors1,
                                           const std::vector<Eigen::Vector3d>& bearings1,
                                           const std::vector<OrbDescriptor>& descriptors2,
                                           const std::vector<Eigen::Vector3d>& bearings2,
                                           const Rigid3d& second_from_first, const EpipolarMatchOptions& options = {});

}  // namespace monotag
