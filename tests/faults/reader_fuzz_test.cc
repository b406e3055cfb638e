// Seeded random mutations of every file a user hands in: each reader must either accept
// the mutated content or refuse it with a monotag::Error (exit 2 or 3 on the command
// line), never crash, hang or throw anything else. MONOTAG_FUZZ_ITERATIONS raises the
// number of mutations per reader (scripts/sanitize.sh runs more under ASan and UBSan).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/estimate.h"
#include "monotag/frontend/calibration_io.h"
#include "monotag/frontend/marker_config.h"
#include "monotag/frontend/recording.h"
#include "monotag/run/run_config.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

int Iterations() {
  const char* text = std::getenv("MONOTAG_FUZZ_ITERATIONS");
  return text != nullptr ? std::max(1, std::atoi(text)) : 1500;
}

// Mutations that real damage and real typing mistakes make: flipped bits, truncation,
// bytes inserted or deleted, digits changed, a chunk duplicated, lines swapped.
class Mutator {
 public:
  explicit Mutator(uint32_t seed) : rng_(seed) {}

  std::string Mutate(std::string text) {
    const int edits = 1 + Uniform(4);
    for (int i = 0; i < edits; ++i) text = MutateOnce(std::move(text));
    return text;
  }

 private:
  int Uniform(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  size_t Position(const std::string& text) { return text.empty() ? 0 : static_cast<size_t>(Uniform(static_cast<int>(text.size()))); }

  std::string MutateOnce(std::string text) {
    static const std::string kInteresting[] = {"-", "0", "1e308", "-1e308", "nan", "inf", "9223372036854775807",
                                               "4294967296", "\"", "{", "}", "[", "]", ",", ":", "\n", "\0",
                                               "\xff", " ", "-0", "1e-320", "null", "true"};
    const size_t at = Position(text);
    switch (Uniform(7)) {
      case 0:
        if (!text.empty()) text[at] = static_cast<char>(text[at] ^ (1 << Uniform(8)));
        break;
      case 1:
        text.resize(at);
        break;
      case 2:
        text.insert(at, kInteresting[Uniform(static_cast<int>(std::size(kInteresting)))]);
        break;
      case 3:
        if (!text.empty()) text.erase(at, 1 + Uniform(8));
        break;
      case 4:
        for (size_t i = at; i < text.size(); ++i)
          if (std::isdigit(static_cast<unsigned char>(text[i]))) {
            text[i] = static_cast<char>('0' + Uniform(10));
            break;
          }
        break;
      case 5: {
        const size_t length = std::min<size_t>(text.size() - std::min(at, text.size()), 1 + Uniform(40));
        text.insert(Position(text), text.substr(at, length));
        break;
      }
      default: {
        const size_t a = text.find('\n', at), b = a == std::string::npos ? a : text.find('\n', a + 1);
        if (b != std::string::npos) std::swap(text[a - 1 < text.size() ? a - 1 : a], text[b - 1]);
        break;
      }
    }
    return text;
  }

  std::mt19937 rng_;
};

// Feeds `iterations` mutations of `seed_content` to `read` through the file at `path`;
// counts the accepted and the refused ones. Anything but a monotag::Error fails the test.
void Fuzz(const std::string& name, const std::string& seed_content, const fs::path& path,
          const std::function<void()>& read) {
  Mutator mutator(std::hash<std::string>{}(name) & 0xffffffffu);
  int accepted = 0, refused = 0;
  WriteFileAtomically(path.string(), seed_content);
  ASSERT_NO_THROW(read()) << name << ": the unmutated seed must be accepted";
  const int iterations = Iterations();
  for (int i = 0; i < iterations; ++i) {
    const std::string content = mutator.Mutate(seed_content);
    WriteFileAtomically(path.string(), content);
    try {
      read();
      ++accepted;
    } catch (const Error&) {
      ++refused;
    } catch (const std::exception& error) {
      FAIL() << name << " mutation " << i << " threw a " << typeid(error).name() << " (" << error.what()
             << ") instead of a monotag::Error; content:\n" << content;
    }
  }
  WriteFileAtomically(path.string(), seed_content);  // for the next reader of the same folder
  EXPECT_GT(refused, 0) << name << ": no mutation was refused, the reader checks nothing";
  ::testing::Test::RecordProperty(name + "_accepted", accepted);
  ::testing::Test::RecordProperty(name + "_refused", refused);
}

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("monotag_fuzz_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const std::string kData = MONOTAG_DATA_DIR;

TEST(ReaderFuzz, CalibrationYaml) {
  const fs::path file = Dir("calib_yaml") / "camera.yaml";
  Fuzz("calibration_yaml", ReadTextFile(kData + "/aruco_single/intrinsics.yml"), file,
       [&] { ReadCalibration(file.string()); });
}

TEST(ReaderFuzz, CalibrationJson) {
  const fs::path file = Dir("calib_json") / "camera.json";
  Fuzz("calibration_json",
       R"({"image_size": [640, 480], "camera_matrix": [[600, 0, 320], [0, 601, 240], [0, 0, 1]],)"
       R"( "dist_coeffs": [0.1, -0.01, 0.002, -0.001, 0.0], "model": "radtan"})",
       file, [&] { ReadCalibration(file.string()); });
}

TEST(ReaderFuzz, EurocSensorYaml) {
  const fs::path file = Dir("calib_euroc") / "sensor.yaml";
  Fuzz("sensor_yaml", ReadTextFile(kData + "/euroc_v101_micro/cam0/sensor.yaml"), file,
       [&] { ReadCalibration(file.string()); });
}

TEST(ReaderFuzz, MarkersJson) {
  const fs::path file = Dir("markers") / "markers.json";
  Fuzz("markers_json",
       R"({"schema": "monotag.markers/1", "dictionary": "DICT_4X4_50",)"
       R"( "anchors": [{"ids": [0, 3], "side_m": 0.048}, {"ids": ["5-9"], "side_m": 0.1}], "constellations": []})",
       file, [&] { ReadMarkerConfig(file.string()); });
}

// A recording folder of two small images: recording.json and timestamps.txt are mutated.
TEST(ReaderFuzz, RecordingManifestAndTimestamps) {
  const fs::path dir = Dir("recording");
  fs::create_directories(dir / "images");
  for (int i = 0; i < 2; ++i)
    cv::imwrite((dir / "images" / ("00000" + std::to_string(i) + ".png")).string(), cv::Mat(16, 16, CV_8UC1, cv::Scalar(40 * i)));
  WriteFileAtomically((dir / "camera.json").string(), R"({"image_size":[16,16],"camera_matrix":[20,0,8,0,20,8,0,0,1]})");
  const auto read = [&] {
    Recording recording = OpenRecording(dir.string(), {});
    RecordingFrame frame;
    while (recording.frames->Next(&frame)) {
    }
  };
  WriteFileAtomically((dir / "timestamps.txt").string(), "0 0.0\n1 0.033333333\n");
  Fuzz("recording_json",
       R"({"schema": "monotag.recording/1", "video": "images/", "timestamps": "timestamps.txt",)"
       R"( "camera": "camera.json", "fps": 30.0})",
       dir / "recording.json", read);
  Fuzz("timestamps_txt", "# index timestamp_s\n0 1403715273.262142976\n1 1403715273.312143\n", dir / "timestamps.txt",
       read);
}

TEST(ReaderFuzz, TumAndEurocTrajectories) {
  const fs::path dir = Dir("trajectory");
  Fuzz("tum", "# t x y z qx qy qz qw\n0.0 1 2 3 0 0 0 1\n0.1 1 2 3.5 0.5 0.5 -0.5 0.5\n0.2 0 0 0 0 0 0 1\n",
       dir / "est.tum", [&] { ReadTrajectory((dir / "est.tum").string()); });
  Fuzz("euroc_csv", "#timestamp,px,py,pz,qw,qx,qy,qz\n1000,1,2,3,1,0,0,0\n2000,1,2,4,0,1,0,0\n3000,0,0,0,1,0,0,0\n",
       dir / "gt.csv", [&] { ReadTrajectory((dir / "gt.csv").string()); });
}

TEST(ReaderFuzz, FramesJsonlForEvaluation) {
  const fs::path file = Dir("frames") / "frames.jsonl";
  std::string lines;
  for (int i = 0; i < 3; ++i)
    lines += R"({"schema":"monotag.frame/1","frame":)" + std::to_string(i) + R"(,"timestamp_s":)" +
             std::to_string(0.1 * i) +
             R"(,"camera":{"valid":true,"map_id":"map_0","metric_state":"metric","world_from_camera":)"
             R"({"t_m":[0.1,0.2,0.3],"q_wxyz":[1,0,0,0]}}})" "\n";
  Fuzz("frames_jsonl", lines, file, [&] { eval::ReadEstimate(file.string()); });
}

TEST(ReaderFuzz, RunProfile) {
  const fs::path file = Dir("profile") / "profile.json";
  Fuzz("profile_json",
       R"({"schema": "monotag.config/1", "tracker": {"orb_features": 1200, "keyframe_inlier_ratio": 0.9},)"
       R"( "metric": {"assist_weight": 0.1}, "admission": {"min_contrast": 20}})",
       file, [&] { LoadRunConfig(file.string(), {}, "full", "", 0); });
}

}  // namespace
}  // namespace monotag
