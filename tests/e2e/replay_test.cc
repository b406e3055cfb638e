// `monotag replay` and `detect --annotate` videos: decoded again, they hold as many frames
// as the run has records, at the input's frame rate (the real ArUco video runs at about
// 5 fps: a 30 fps replay would play it six times too fast), at the input's size.
#include <gtest/gtest.h>

#include <opencv2/videoio.hpp>

#include "e2e_support.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_replay_", name); }
const std::string kAruco = std::string(MONOTAG_DATA_DIR) + "/aruco_single";

struct Decoded {
  int frames = 0;
  double fps = 0.0;
  cv::Size size;
};

Decoded Decode(const fs::path& video) {
  cv::VideoCapture capture(video.string());
  Decoded d;
  d.fps = capture.get(cv::CAP_PROP_FPS);
  cv::Mat frame;
  while (capture.read(frame)) {
    ++d.frames;
    d.size = frame.size();
  }
  return d;
}

TEST(Replay, TheRealVideoPlaysAtItsOwnRateWithEveryFrame) {
  const fs::path out = Temp("aruco_run"), video = Temp("aruco.avi");
  ASSERT_EQ(Monotag("run " + kAruco + "/video.avi --calib " + kAruco + "/intrinsics.yml --markers " + kAruco +
                    "/markers.json --out " + out.string() + " --force"),
            0);
  ASSERT_EQ(Monotag("replay " + out.string() + " --video " + video.string() + " --force"), 0);
  const Decoded source = Decode(kAruco + "/video.avi"), replay = Decode(video);
  ASSERT_GT(source.frames, 100);
  EXPECT_EQ(replay.frames, source.frames);
  EXPECT_NEAR(replay.fps, source.fps, 0.01);
  EXPECT_LT(replay.fps, 6.0);
  EXPECT_EQ(replay.size, cv::Size(640, 480));
  EXPECT_EQ(Monotag("replay " + out.string() + " --video " + video.string()), 3) << "replaced only with --force";
  EXPECT_FALSE(fs::exists(Temp(".aruco.partial.avi")));
}

TEST(Replay, ARunOfSomeFramesReplaysThoseAtTheRecordingsRate) {
  const fs::path rec = Temp("rec"), out = Temp("rec_run"), video = Temp("rec.mp4");
  ASSERT_EQ(Monotag("synth --scenario wrist_dynamic --frames 30 --fps 15 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --frames 5:25 --out " + out.string() + " --force"), 0);
  ASSERT_EQ(Monotag("replay " + out.string() + " --video " + video.string() + " --force"), 0);
  const Decoded replay = Decode(video);
  EXPECT_EQ(replay.frames, 20);
  EXPECT_NEAR(replay.fps, 15.0, 0.01);
  EXPECT_EQ(Monotag("replay " + out.string() + " --video " + Temp("replay.gif").string()), 2);
  EXPECT_EQ(Monotag("replay " + rec.string() + " --video " + Temp("x.avi").string()), 3) << "not a run's output";
}

TEST(Replay, AnnotatedDetectionsPlayAtTheInputsRate) {
  const fs::path video = Temp("detect.avi");
  ASSERT_EQ(Monotag("detect " + kAruco + "/video.avi --annotate " + video.string() + " --json " +
                    Temp("detect.json").string() + " --force"),
            0);
  const Decoded source = Decode(kAruco + "/video.avi"), annotated = Decode(video);
  EXPECT_EQ(annotated.frames, source.frames);
  EXPECT_NEAR(annotated.fps, source.fps, 0.01);
}

}  // namespace
}  // namespace monotag
