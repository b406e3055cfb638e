#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/frontend/recording.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

const std::string kData = MONOTAG_DATA_DIR;

fs::path MakeImageFolder(const std::string& name, const std::vector<cv::Size>& sizes) {
  const fs::path dir = fs::temp_directory_path() / ("monotag_rec_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (size_t i = 0; i < sizes.size(); ++i) {
    char file[32];
    std::snprintf(file, sizeof(file), "%06zu.png", i);
    cv::imwrite((dir / file).string(), cv::Mat(sizes[i], CV_8UC3, cv::Scalar(10, 20, 30 + i)));
  }
  return dir;
}

std::vector<RecordingFrame> ReadAll(FrameSource& source) {
  std::vector<RecordingFrame> frames;
  RecordingFrame frame;
  while (source.Next(&frame)) frames.push_back(frame);
  return frames;
}

TEST(Recording, ImageFolderWithTimestampsFile) {
  const fs::path dir = MakeImageFolder("stamps", {{32, 24}, {32, 24}, {32, 24}});
  WriteFileAtomically((dir / "timestamps.txt").string(), "0 10.0\n1 10.05\n2 10.1000000015\n");
  auto source = OpenFrameSource(dir.string(), {});
  EXPECT_EQ(source->frame_count(), 3);
  const auto frames = ReadAll(*source);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[1].timestamp_ns, 10050000000);
  EXPECT_EQ(frames[2].timestamp_ns, 10100000001);
  EXPECT_EQ(frames[0].image.channels, 1);  // gray by default
  EXPECT_EQ(frames[0].image.width, 32);
}

TEST(Recording, ImageFolderFallsBackToFps) {
  const fs::path dir = MakeImageFolder("fps", {{16, 16}, {16, 16}});
  FrameSourceOptions options;
  options.fallback_fps = 20.0;
  options.grayscale = false;
  auto source = OpenFrameSource(dir.string(), options);
  const auto frames = ReadAll(*source);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].timestamp_ns, 50000000);
  EXPECT_EQ(frames[1].image.channels, 3);
}

TEST(Recording, FramesOfDifferentSizeNameTheFrame) {
  const fs::path dir = MakeImageFolder("sizes", {{16, 16}, {16, 16}, {20, 16}});
  auto source = OpenFrameSource(dir.string(), {});
  try {
    ReadAll(*source);
    FAIL();
  } catch (const IoError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("frame 2"), std::string::npos) << what;
    EXPECT_NE(what.find("000002.png"), std::string::npos) << what;
  }
}

TEST(Recording, NonMonotonicTimestampsAreRejected) {
  const fs::path dir = MakeImageFolder("mono", {{16, 16}, {16, 16}, {16, 16}});
  WriteFileAtomically((dir / "timestamps.txt").string(), "0 1.0\n1 1.1\n2 1.05\n");
  auto source = OpenFrameSource(dir.string(), {});
  try {
    ReadAll(*source);
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("not increasing at frame 2"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("timestamps.txt"), std::string::npos);
  }
  // A count mismatch is caught up front.
  WriteFileAtomically((dir / "timestamps.txt").string(), "0 1.0\n1 1.1\n");
  EXPECT_THROW(OpenFrameSource(dir.string(), {}), IoError);
}

TEST(Recording, UnreadableInputsAreIoErrors) {
  EXPECT_THROW(OpenFrameSource("/nonexistent/video.mp4", {}), IoError);
  const fs::path empty = fs::temp_directory_path() / "monotag_rec_empty";
  fs::create_directories(empty);
  EXPECT_THROW(OpenFrameSource(empty.string(), {}), IoError);
  const fs::path broken = MakeImageFolder("broken", {{16, 16}});
  WriteFileAtomically((broken / "000001.png").string(), "not a png");
  auto source = OpenFrameSource(broken.string(), {});
  RecordingFrame frame;
  EXPECT_TRUE(source->Next(&frame));
  EXPECT_THROW(source->Next(&frame), IoError);
}

TEST(Recording, ReadsEurocLayoutWithCalibration) {
  const std::string path = kData + "/euroc_v101_micro";
  Recording recording = OpenRecording(path, {});
  ASSERT_TRUE(recording.camera.has_value());
  EXPECT_EQ(recording.camera->width(), 752);
  EXPECT_EQ(recording.frames->frame_count(), 19);  // every 5th of the first 95 frames
  RecordingFrame frame;
  ASSERT_TRUE(recording.frames->Next(&frame));
  EXPECT_EQ(frame.timestamp_ns, 1403715273262142976);
  EXPECT_EQ(frame.image.width, 752);
  EXPECT_EQ(frame.image.height, 480);
}

TEST(Recording, StreamsAVideoFile) {
  const std::string path = kData + "/aruco_single/video.avi";
  auto source = OpenFrameSource(path, {});
  const auto frames = ReadAll(*source);
  EXPECT_EQ(frames.size(), 145u);
  EXPECT_EQ(frames[0].image.width, 640);
  EXPECT_GT(frames[1].timestamp_ns, frames[0].timestamp_ns);
}

TEST(Recording, RecordingFolderManifest) {
  const fs::path dir = fs::temp_directory_path() / "monotag_rec_manifest";
  fs::remove_all(dir);
  MakeImageFolder("manifest_images", {{64, 48}, {64, 48}});
  fs::create_directories(dir);
  fs::rename(fs::temp_directory_path() / "monotag_rec_manifest_images", dir / "images");
  WriteFileAtomically((dir / "camera.json").string(),
                      R"({"image_size":[64,48],"camera_matrix":[50,0,32,0,50,24,0,0,1]})");
  WriteFileAtomically((dir / "recording.json").string(),
                      R"({"schema":"monotag.recording/1","video":"images/","camera":"camera.json","fps":10})");
  Recording recording = OpenRecording(dir.string(), {});
  ASSERT_TRUE(recording.camera.has_value());
  EXPECT_EQ(recording.camera->model(), CameraModelType::kPinhole);
  const auto frames = ReadAll(*recording.frames);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].timestamp_ns, 100000000);

  WriteFileAtomically((dir / "recording.json").string(), R"({"schema":"monotag.recording/1"})");
  EXPECT_THROW(OpenRecording(dir.string(), {}), ConfigError);
  // A misspelt key would silently fall back to a default.
  WriteFileAtomically((dir / "recording.json").string(),
                      R"({"schema":"monotag.recording/1","video":"images/","timestamp":"t.txt"})");
  try {
    OpenRecording(dir.string(), {});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("unknown key 'timestamp'"), std::string::npos) << error.what();
  }
}

TEST(Recording, DevicesAndPipesAreRefusedWithTheirKind) {
  try {
    OpenFrameSource("/dev/null", {});
    FAIL() << "expected an IoError";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("is a character device"), std::string::npos) << error.what();
  }
}

// 12-bit data in 16-bit files divided by 256 left images almost black (values 0-15).
TEST(Recording, TwelveBitDataInSixteenBitImagesKeepsItsContrast) {
  const fs::path dir = fs::temp_directory_path() / "monotag_rec_12bit";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int i = 0; i < 2; ++i) {
    cv::Mat image(8, 8, CV_16UC1, cv::Scalar(0));
    image.at<uint16_t>(0, 0) = 4095;
    image.at<uint16_t>(1, 1) = 2048;
    cv::imwrite((dir / ("00000" + std::to_string(i) + ".png")).string(), image);
  }
  auto source = OpenFrameSource(dir.string(), {});
  const auto frames = ReadAll(*source);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].image.pixels[0], 255);
  EXPECT_EQ(frames[1].image.pixels[9], 128);
}

}  // namespace
}  // namespace monotag
