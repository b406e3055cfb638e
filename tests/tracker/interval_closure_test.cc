// Interval closure on a hand-built metric map: a walk from anchor A (registered) along a
// marker-free stretch to two new markers at B. The map's keyframes follow the true walk,
// except that the visual scale of the stretch shrinks to `drift` on the way, and stays so
// around B. B's views (true, metric) must measure that scale, hold B back from registration
// until they do, and correct the interval only when the discrepancy passes the gate.
#include "metric/interval_closure.h"

#include <gtest/gtest.h>

#include "metric/anchor_ranges.h"
#include "metric/anchor_views.h"

namespace monotag {
namespace {

const Camera kCamera(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});
constexpr double kSide = 0.1;

// Cameras look along world +y (camera x = world x, camera y = world -z); the markers at
// y = 1 are tilted by 50 degrees from the image plane, as on a desk seen from above (a
// fronto-parallel marker pins the camera centre down badly across the line of sight).
Eigen::Quaterniond Facing() {
  Eigen::Matrix3d world_from_camera;
  world_from_camera << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return Eigen::Quaterniond(world_from_camera);
}

Rigid3d MarkerPose(const Eigen::Vector3d& position) {
  return Rigid3d(Facing() * Eigen::Quaterniond(Eigen::AngleAxisd(0.87, Eigen::Vector3d::UnitX())),
                 position);
}

const std::map<int, Rigid3d>& TrueMarkers() {
  static const std::map<int, Rigid3d> markers = {{0, MarkerPose({0.15, 1.0, 0.0})},
                                                 {5, MarkerPose({3.55, 1.0, 0.0})},
                                                 {6, MarkerPose({3.75, 1.1, 0.1})}};
  return markers;
}

// The other IPPE flip of a view: the marker's normal mirrored about the line of sight, a
// few millimetres further along it (as the flips of a small marker differ).
Rigid3d OtherFlip(const Rigid3d& camera_from_marker) {
  const Eigen::Vector3d ray = camera_from_marker.translation.normalized();
  const Eigen::Vector3d normal = camera_from_marker.rotation * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d mirrored = 2.0 * normal.dot(ray) * ray - normal;
  return Rigid3d(Eigen::Quaterniond::FromTwoVectors(normal, mirrored) * camera_from_marker.rotation,
                 camera_from_marker.translation + 0.003 * ray);
}

KeyFrameMarker Observe(const Rigid3d& true_camera_from_world, int id, bool ambiguous = false) {
  KeyFrameMarker o;
  o.id = id;
  o.side_m = kSide;
  o.resolved = !ambiguous;
  o.rms_px = 0.02;
  const Rigid3d camera_from_marker = true_camera_from_world * TrueMarkers().at(id);
  o.camera_from_marker = {camera_from_marker};
  if (ambiguous) o.camera_from_marker.push_back(OtherFlip(camera_from_marker));
  const double h = kSide / 2;
  const Eigen::Vector3d corners[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (int k = 0; k < 4; ++k) o.corners_px[k] = *kCamera.Project(camera_from_marker * corners[k]);
  return o;
}

struct Walk {
  Map map{MapId(0)};
  std::vector<Eigen::Vector3d> truth;  // true camera centres, one per keyframe
  std::vector<KeyFrameId> ids;

  // Keyframes 0-3 see anchor A, 4-12 nothing, the last `b_views` see markers 5 and 6
  // (IPPE-ambiguous in every view when `b_ambiguous`).
  Walk(double drift, int b_views, bool b_ambiguous = false) {
    map.SetMetric();
    MarkerLandmark& a = map.mutable_marker(0);
    a.id = 0;
    a.side_m = kSide;
    a.registered = true;
    a.world_from_marker = TrueMarkers().at(0);
    std::vector<double> xs = {0.0, 0.1, 0.2, 0.3};
    for (int k = 0; k < 9; ++k) xs.push_back(0.6 + 0.3 * k);
    for (int k = 0; k < b_views; ++k) xs.push_back(3.2 + 0.15 * k);
    const int first_b = 13;
    Eigen::Vector3d drifted = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < xs.size(); ++k) {
      truth.emplace_back(xs[k], 0.0, 0.02 * std::sin(1.7 * k));
      // The step's scale falls linearly from 1 at A's last view to `drift` at B's first.
      if (k > 0) {
        const double progress =
            std::clamp((static_cast<double>(k) - 3.0) / (first_b - 3.0), 0.0, 1.0);
        drifted += (1.0 + (drift - 1.0) * progress) * (truth[k] - truth[k - 1]);
      }
      const Rigid3d true_camera_from_world = Rigid3d(Facing(), truth[k]).Inverse();
      KeyFrame kf;
      kf.frame = FrameId(static_cast<int>(k) * 8);
      kf.camera_from_world = Rigid3d(Facing(), drifted).Inverse();
      if (k < 4) kf.markers.push_back(Observe(true_camera_from_world, 0));
      if (static_cast<int>(k) >= first_b)
        for (const int id : {5, 6}) kf.markers.push_back(Observe(true_camera_from_world, id, b_ambiguous));
      ids.push_back(map.AddKeyFrame(kf));
      if (k > 0) {
        map.mutable_keyframe(ids[k]).parent = ids[k - 1];
        map.mutable_keyframe(ids[k - 1]).children.insert(ids[k]);
        map.mutable_keyframe(ids[k]).covisibility[ids[k - 1]] = 200;
        map.mutable_keyframe(ids[k - 1]).covisibility[ids[k]] = 200;
      }
    }
  }

  // Points on a wall 3 m ahead seen by every B-region keyframe, placed in the map at its
  // drifted scale (the B region is the truth shrunk by `drift` about its first keyframe),
  // so that they reproject exactly: the background the commit gates measure.
  void AddWallPoints(double drift) {
    const size_t first_b = 13;
    const Eigen::Vector3d origin_true = truth[first_b];
    const Eigen::Vector3d origin_map =
        map.keyframe(ids[first_b]).camera_from_world.Inverse().translation;
    for (int n = 0; n < 20; ++n) {
      const Eigen::Vector3d on_wall(3.2 + 0.05 * n, 3.0, -0.3 + 0.03 * (n % 7));
      const MapPointId point = map.AddMapPoint(origin_map + drift * (on_wall - origin_true),
                                               OrbDescriptor{}, ids[first_b]);
      for (size_t k = first_b; k < ids.size(); ++k) {
        KeyFrame& kf = map.mutable_keyframe(ids[k]);
        KeyPointObservation keypoint;
        keypoint.bearing = Eigen::Vector3d::UnitZ();  // unused here
        keypoint.pixel = *kCamera.Project(Rigid3d(Facing(), truth[k]).Inverse() * on_wall);
        kf.keypoints.push_back(keypoint);
        kf.point_of_keypoint.push_back(MapPointId());
        map.AddObservation(ids[k], static_cast<int>(kf.keypoints.size()) - 1, point);
      }
    }
  }

  double CentreError(size_t k) const {
    return ((map.keyframe(ids[k]).camera_from_world.Inverse().translation) - truth[k]).norm();
  }
};

TEST(IntervalClosure, NewAnchorsWaitForTheirClosureBeforeRegistering) {
  Walk walk(0.9, 3);  // 6 observations: fewer than the 8 a closure needs
  EXPECT_EQ(AnchorsAwaitingClosure(walk.map), std::set<int>({5, 6}));
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, MetricOptions(), LocalBundleOptions());
  EXPECT_FALSE(result.evaluated);
  EXPECT_EQ(result.reason, "too_few_views");
  EXPECT_TRUE(RegisterAnchors(kCamera, &walk.map, MetricOptions(), nullptr).empty());
  EXPECT_FALSE(walk.map.markers().at(5).registered);
}

TEST(IntervalClosure, ADriftedScaleIsCorrectedOverTheInterval) {
  Walk walk(0.9, 6);
  const double error_before = walk.CentreError(walk.ids.size() - 1);
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, MetricOptions(), LocalBundleOptions());
  ASSERT_TRUE(result.evaluated) << result.reason;
  std::printf("%s\nlast centre off by %.1f mm before, %.1f mm after\n",
              IntervalClosureDetail(result).c_str(), 1e3 * error_before,
              1e3 * walk.CentreError(walk.ids.size() - 1));
  EXPECT_NEAR(result.scale, 1.0 / 0.9, 0.005);
  EXPECT_LT(result.sigma, 0.01);
  EXPECT_TRUE(result.discrepant);
  ASSERT_TRUE(result.committed) << result.reason;
  EXPECT_EQ(result.marker, 5);
  EXPECT_TRUE(walk.map.markers().at(5).registered);
  // A stays where it was; B's keyframes come most of the way back to their true places (the
  // graph spreads the scale change over the stretch, not exactly as it drifted: 230 mm off
  // before, 28 mm after; the tracker's joint BA then refines with the points and anchors).
  EXPECT_LT(walk.CentreError(0), 1e-9);
  EXPECT_GT(error_before, 0.2);
  EXPECT_LT(walk.CentreError(walk.ids.size() - 1), 0.25 * error_before);
  EXPECT_LT(
      (walk.map.markers().at(5).world_from_marker.translation - TrueMarkers().at(5).translation)
          .norm(),
      0.25 * error_before);
}

// Small anchors at B that no single view resolves: their camera centres in the marker frame
// depend on the flip, their range and bearing do not. The ranges measure the drift, the
// correction commits, and B's views together decide the flip that registers them.
TEST(IntervalClosure, AnchorsAmbiguousInEveryViewMeasureTheScaleByTheirRanges) {
  Walk walk(0.9, 6, /*b_ambiguous=*/true);
  const double error_before = walk.CentreError(walk.ids.size() - 1);
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, MetricOptions(), LocalBundleOptions());
  ASSERT_TRUE(result.evaluated) << result.reason;
  std::printf("%s\n", IntervalClosureDetail(result).c_str());
  EXPECT_EQ(result.method, "ranges");
  EXPECT_NEAR(result.scale, 1.0 / 0.9, 0.005);
  EXPECT_LT(result.sigma, 0.01);
  ASSERT_TRUE(result.committed) << result.reason;
  EXPECT_TRUE(walk.map.markers().at(5).registered);
  EXPECT_LT(walk.CentreError(walk.ids.size() - 1), 0.25 * error_before);
  // Registered on the true flip: its plane within a degree of the truth.
  const Eigen::Vector3d normal = walk.map.markers().at(5).world_from_marker.rotation * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d true_normal = TrueMarkers().at(5).rotation * Eigen::Vector3d::UnitZ();
  EXPECT_GT(normal.dot(true_normal), std::cos(1.0 * M_PI / 180.0));
}

// The same walk without drift: consistent by the ranges, B released, and its markers
// registered from their views together.
TEST(IntervalClosure, AmbiguousAnchorsAtAConsistentScaleRegisterFromTheirViewsTogether) {
  Walk walk(1.0, 6, /*b_ambiguous=*/true);
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, MetricOptions(), LocalBundleOptions());
  ASSERT_TRUE(result.evaluated) << result.reason;
  EXPECT_EQ(result.reason, "scale_consistent");
  EXPECT_NEAR(result.scale, 1.0, 0.005);
  std::vector<std::string> details;
  EXPECT_EQ(RegisterAnchors(kCamera, &walk.map, MetricOptions(), &details), std::vector<int>({5, 6}));
  ASSERT_FALSE(details.empty());
  EXPECT_NE(details[0].find("placed by its views together"), std::string::npos) << details[0];
  EXPECT_LT((walk.map.markers().at(6).world_from_marker.translation - TrueMarkers().at(6).translation).norm(), 0.005);
}

// Views of one marker from cameras whose map positions are the true ones times `map_scale`.
std::vector<AnchorRangeView> RangeViews(double map_scale, const std::vector<Eigen::Vector3d>& true_centres) {
  const Eigen::Vector3d marker(0.2, 1.5, -0.4);
  std::vector<AnchorRangeView> views;
  for (size_t i = 0; i < true_centres.size(); ++i) {
    AnchorRangeView v;
    v.keyframe = KeyFrameId(static_cast<KeyFrameId::ValueType>(i));
    v.centre_map = map_scale * true_centres[i];
    v.to_marker_world = marker - true_centres[i];
    v.range_sigma_m = 0.004;
    v.lateral_sigma_m = 0.0002;
    views.push_back(v);
  }
  return views;
}

TEST(AnchorRanges, TheFitRecoversTheMapScaleAndDropsAWrongRange) {
  std::vector<Eigen::Vector3d> centres;
  for (int i = 0; i < 10; ++i) centres.emplace_back(0.05 * i, 0.03 * (i % 3), 0.01 * i);
  std::vector<AnchorRangeView> views = RangeViews(0.8, centres);
  views[4].to_marker_world *= 1.1;  // a range 10 % long: 15 cm, about 40 sigma
  const RangeScaleFit fit = FitRangeScale(views);
  ASSERT_TRUE(fit.usable);
  EXPECT_EQ(fit.views, 9);
  EXPECT_NEAR(fit.scale, 1.0 / 0.8, 1e-6);
  EXPECT_GT(fit.sigma, 0.0);
  EXPECT_LT(fit.sigma, 0.01);
  EXPECT_NEAR(fit.travel_m, (centres.back() - centres.front()).norm(), 1e-9);
}

TEST(AnchorRanges, ACameraThatOnlyTurnsMeasuresNoScale) {
  // One centre for every view: any scale explains them, and the travel says so.
  const RangeScaleFit fit = FitRangeScale(RangeViews(0.8, std::vector<Eigen::Vector3d>(6, Eigen::Vector3d::Zero())));
  EXPECT_FALSE(fit.usable);
}

TEST(IntervalClosure, AConsistentScaleIsLeftAloneAndReleasesTheAnchor) {
  Walk walk(0.99, 6);
  const Rigid3d last_before = walk.map.keyframe(walk.ids.back()).camera_from_world;
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, MetricOptions(), LocalBundleOptions());
  ASSERT_TRUE(result.evaluated) << result.reason;
  EXPECT_NEAR(result.scale, 1.0 / 0.99, 0.005);
  EXPECT_FALSE(result.discrepant);
  EXPECT_EQ(result.reason, "scale_consistent");
  EXPECT_EQ(walk.map.keyframe(walk.ids.back()).camera_from_world.translation,
            last_before.translation);
  EXPECT_TRUE(walk.map.markers().at(5).closure_checked);
  EXPECT_TRUE(AnchorsAwaitingClosure(walk.map).empty());  // 6 shares B's region and its closure
  EXPECT_EQ(RegisterAnchors(kCamera, &walk.map, MetricOptions(), nullptr),
            std::vector<int>({5, 6}));
}

TEST(IntervalClosure, WithReanchoringDisabledTheDiscrepancyIsOnlyReported) {
  Walk walk(0.9, 6);
  MetricOptions options;
  options.reanchoring = false;
  const Rigid3d last_before = walk.map.keyframe(walk.ids.back()).camera_from_world;
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, options, LocalBundleOptions());
  ASSERT_TRUE(result.evaluated) << result.reason;
  EXPECT_TRUE(result.discrepant);
  EXPECT_FALSE(result.attempted);
  EXPECT_EQ(result.reason, "reanchoring_disabled");
  EXPECT_EQ(walk.map.keyframe(walk.ids.back()).camera_from_world.translation,
            last_before.translation);
  EXPECT_TRUE(walk.map.markers().at(5).closure_checked);
}

// A collapsed stretch (the map 0.3 times too small by B): the measured scale is far beyond
// what the depth-ratio gate lets a correction change, so the map is left as it was, its
// scale is reported contradicted from the first keyframe after A's last view of an
// anchor, and B is not released into it.
TEST(IntervalClosure, AScaleBeyondCorrectionIsContradictedNotApplied) {
  Walk walk(0.3, 6);
  walk.AddWallPoints(0.3);
  const Rigid3d last_before = walk.map.keyframe(walk.ids.back()).camera_from_world;
  const IntervalClosureResult result =
      TryIntervalClosure(kCamera, &walk.map, MetricOptions(), LocalBundleOptions());
  ASSERT_TRUE(result.evaluated) << result.reason;
  EXPECT_NEAR(result.scale, 1.0 / 0.3, 0.02);
  EXPECT_TRUE(result.attempted);
  EXPECT_FALSE(result.committed);
  EXPECT_EQ(result.reason, "depth_ratio");
  ASSERT_TRUE(result.scale_contradicted);
  EXPECT_EQ(result.contradicted_from, walk.ids[4]);  // A is seen up to keyframe 3
  EXPECT_TRUE(walk.map.keyframe(walk.ids.back())
                  .camera_from_world.translation.isApprox(last_before.translation));
  EXPECT_TRUE(walk.map.markers().count(5) == 0 || !walk.map.markers().at(5).registered);
  EXPECT_EQ(AnchorsAwaitingClosure(walk.map), std::set<int>({5, 6}));
}

// The commit gates of docs/method.md on measured backgrounds: each refuses on its own.
TEST(IntervalClosure, CommitGatesRefuseWhatTheCorrectionBreaks) {
  const MetricOptions options;
  BackgroundFit before;
  before.observations = 1000;
  before.rms_px = 1.0;
  before.region_median_depth = 2.0;
  BackgroundFit after = before;
  after.region_median_depth = 2.1;
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "");
  after.region_median_depth = 2.6;  // x 1.3
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "depth_ratio");
  after.region_median_depth = 1.5;  // x 0.75
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "depth_ratio");
  after = before;
  after.positive_fraction = 0.97;
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "negative_depth");
  after = before;
  after.rms_px = 1.6;
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "background_rms");
  before.rms_px = 2.8;
  after.rms_px = 3.1;  // within + 0.5 px, but above the 3 px ceiling it was under
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "background_rms");
  before.rms_px = 3.4;
  after.rms_px = 3.6;
  EXPECT_EQ(ReanchorGateFailure(before, after, options), "");
}

}  // namespace
}  // namespace monotag
