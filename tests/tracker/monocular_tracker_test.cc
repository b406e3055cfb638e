// The tracker's per-frame state machine on a rendered textured scene (no markers): it
// starts from two views, tracks, loses the view during a blank stretch, relocalises into the
// same map after a short gap, and after a long gap too (or, without relocalisation in the
// Atlas, starts a new map).
#include <gtest/gtest.h>

#include <set>

#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "monotag/tracker/monocular_tracker.h"

namespace monotag {
namespace {

class TrackerStates : public ::testing::Test {
 protected:
  synth::Scene scene_ = synth::MakeScenario("no_markers", 3);
  synth::Renderer renderer_{scene_, 2};
  std::unique_ptr<MonocularTracker> tracker_;
  int64_t next_ = 0;  // input frame numbers keep counting across the rendered clips

  void SetUp() override {
    MonocularTrackerOptions options;
    options.metric.enabled = false;
    options.max_lost_frames = 4;
    tracker_ = std::make_unique<MonocularTracker>(renderer_.camera(), options);
  }
  void Feed(const Image& image) {
    const int64_t frame = next_++;
    tracker_->ProcessPrepared(tracker_->PrepareFrame(frame, frame * 33'333'333, image, nullptr));
  }
  void FeedRendered(int first, int last) {
    for (int f = first; f < last; ++f) Feed(renderer_.Render(f));
  }
  void FeedBlank(int count) {
    const Camera& camera = renderer_.camera();
    for (int i = 0; i < count; ++i) Feed(Image(camera.width(), camera.height(), 1));
  }
  const TrackedFrame& Last() const { return tracker_->frames().back(); }
  // A frame carries a map only with a pose, and never a map that was merged away.
  void ExpectNoMapWithoutPose() const {
    for (const TrackedFrame& f : tracker_->frames()) {
      if (f.reason != "ok") {
        EXPECT_EQ(f.map, -1) << "frame " << f.frame << " has a map but no pose (" << f.reason << ")";
      }
      if (f.map >= 0) {
        EXPECT_FALSE(tracker_->atlas().maps()[f.map]->empty()) << "frame " << f.frame << " in a merged map";
      }
    }
  }
  int Count(EventType type) const {
    int n = 0;
    for (const MapEvent& e : tracker_->events()) n += e.type == type;
    return n;
  }
};

TEST_F(TrackerStates, StartTrackLoseRelocaliseAndNewMap) {
  // Start: no pose until two views with parallax, then tracking in map 0.
  FeedRendered(0, 30);
  ASSERT_EQ(Count(EventType::kInitialization), 1);
  const MapEvent& start = tracker_->events().front();
  ASSERT_EQ(start.type, EventType::kInitialization) << start.detail;
  ASSERT_GT(start.frame, 1);  // the reference frame and a later one with parallax
  int waiting = 0;
  for (int64_t f = 0; f < start.frame; ++f) waiting += tracker_->frames()[f].reason != "ok";
  EXPECT_GE(waiting, 1) << "every frame before the initialisation had a pose";
  EXPECT_EQ(Last().reason, "ok");
  EXPECT_EQ(Last().map, 0);
  EXPECT_EQ(Last().source, "orb");

  // Lose: blank frames have no evidence; within max_lost_frames the map is kept.
  FeedBlank(3);
  EXPECT_EQ(Last().map, -1);
  EXPECT_EQ(Last().reason.rfind("lost_", 0), 0u) << Last().reason;
  EXPECT_EQ(Count(EventType::kLost), 0);

  // Relocalise: the view comes back near where it left, into the same map.
  FeedRendered(30, 40);
  EXPECT_EQ(Count(EventType::kRelocalization), 1);
  EXPECT_EQ(Last().reason, "ok");
  EXPECT_EQ(Last().map, 0);

  // A persistent loss ends the map's tracking; the first frames that see map 0's places
  // again are relocalised in it before any new map starts.
  FeedBlank(8);
  EXPECT_EQ(Count(EventType::kLost), 1);
  FeedRendered(60, 100);
  EXPECT_EQ(Count(EventType::kNewMap), 0);
  EXPECT_GE(Count(EventType::kRelocalization), 2);
  EXPECT_EQ(Last().reason, "ok");
  EXPECT_EQ(Last().map, 0);
  ExpectNoMapWithoutPose();
}

// Without relocalisation in the Atlas's maps the same persistent loss starts map 1, which
// either stays a map of its own or merges into map 0 once it sees map 0's places.
TEST_F(TrackerStates, WithoutAtlasRelocalisationAPersistentLossStartsANewMap) {
  MonocularTrackerOptions options;
  options.metric.enabled = false;
  options.max_lost_frames = 4;
  options.relocalization_other_map_places = 0;
  tracker_ = std::make_unique<MonocularTracker>(renderer_.camera(), options);
  FeedRendered(0, 30);
  FeedBlank(8);
  EXPECT_EQ(Count(EventType::kLost), 1);
  FeedRendered(60, 100);
  EXPECT_EQ(Count(EventType::kNewMap), 1);
  EXPECT_EQ(Count(EventType::kInitialization), 2);
  std::set<int> maps;
  for (const TrackedFrame& f : tracker_->frames()) maps.insert(f.map);
  EXPECT_TRUE(maps.count(1) || Count(EventType::kMapMerge) == 1) << "no frame in a second map, and no merge";
  ExpectNoMapWithoutPose();
}

}  // namespace
}  // namespace monotag
