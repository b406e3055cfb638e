#include "monotag/frontend/recording.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <sstream>

#include "image_convert.h"
#include "png_gray8.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/frontend/calibration_io.h"

#include <spdlog/spdlog.h>

namespace monotag {
namespace fs = std::filesystem;
namespace {

std::string FileKindName(const fs::file_status& status) {
  switch (status.type()) {
    case fs::file_type::fifo: return "a pipe";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file or folder";
  }
}

bool IsImageFile(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
         ext == ".tiff" || ext == ".pgm" || ext == ".ppm";
}

std::vector<std::string> ListImages(const fs::path& folder) {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// `index timestamp_s` or `timestamp_s` per line; '#' starts a comment.
std::vector<TimestampNs> ReadTimestampsFile(const std::string& path) {
  std::vector<TimestampNs> stamps;
  ForEachDataLine(path, [&](const std::string& line, int line_number) {
    std::istringstream fields(line);
    std::vector<std::string> tokens;
    std::string token;
    while (fields >> token) tokens.push_back(token);
    if (tokens.empty()) return;
    if (tokens.size() > 2)
      throw IoError("timestamps '" + path + "' line " + std::to_string(line_number) +
                    ": expected 'index timestamp_s'");
    if (tokens.size() == 2 && tokens[0] != std::to_string(stamps.size()))
      throw IoError("timestamps '" + path + "' line " + std::to_string(line_number) +
                    ": frame index " + tokens[0] + " out of order (expected " +
                    std::to_string(stamps.size()) + ")");
    TimestampNs t_ns;
    if (!ParseDecimalSecondsToNs(tokens.back(), &t_ns))
      throw IoError("timestamps '" + path + "' line " + std::to_string(line_number) +
                    ": bad timestamp '" + tokens.back() + "' (expected seconds, at most " +
                    std::to_string(kMaxTimestampSeconds) + ")");
    stamps.push_back(t_ns);
  });
  return stamps;
}

// Where timestamps come from: a table (file / csv) or a constant rate.
class Clock {
 public:
  Clock(std::vector<TimestampNs> table, std::string table_origin, double fps)
      : table_(std::move(table)), table_origin_(std::move(table_origin)), fps_(fps) {}

  TimestampNs At(int64_t index) const {
    if (table_origin_.empty()) {
      return static_cast<TimestampNs>(std::llround(static_cast<double>(index) * 1e9 / fps_));
    }
    if (index >= static_cast<int64_t>(table_.size()))
      throw IoError("timestamps '" + table_origin_ + "' have " + std::to_string(table_.size()) +
                    " entries but the recording has more frames (frame " + std::to_string(index) +
                    ")");
    return table_[index];
  }
  bool has_table() const { return !table_origin_.empty(); }
  size_t table_size() const { return table_.size(); }
  const std::string& origin() const { return table_origin_; }

 private:
  std::vector<TimestampNs> table_;
  std::string table_origin_;
  double fps_;
};

Clock MakeClock(const FrameSourceOptions& options, const std::string& default_timestamps,
                const std::string& input, double input_fps) {
  std::string path = options.timestamps_path;
  if (path.empty() && !default_timestamps.empty() && fs::exists(default_timestamps))
    path = default_timestamps;
  if (!path.empty()) return Clock(ReadTimestampsFile(path), path, 0.0);
  const double fps = input_fps > 0.0 ? input_fps : options.fallback_fps;
  if (!(fps > 0.0)) throw ConfigError("fps must be positive, got " + std::to_string(fps));
  Log()->warn("'{}' has no timestamps: using a constant {} fps", input, fps);
  return Clock({}, "", fps);
}

void WarnOnceAboutDepth(const std::string& source, SixteenBitDepth* depth, bool* warned) {
  if (*warned || depth->significant_bits == 0 || depth->significant_bits == 16) return;
  *warned = true;
  Log()->warn("{}: 16-bit images with values below {}: read as {}-bit data", source,
              1 << depth->significant_bits, depth->significant_bits);
}

// Enforces what every source guarantees: one image size, strictly increasing timestamps.
class FrameChecks {
 public:
  void Check(const RecordingFrame& frame, const std::string& timestamps_origin) {
    if (count_ > 0) {
      if (frame.image.width != width_ || frame.image.height != height_)
        throw IoError("frame " + std::to_string(frame.index) + " ('" + frame.origin + "') is " +
                      std::to_string(frame.image.width) + "x" + std::to_string(frame.image.height) +
                      " but earlier frames are " + std::to_string(width_) + "x" +
                      std::to_string(height_));
      if (frame.timestamp_ns <= last_timestamp_ns_)
        throw IoError("timestamps" +
                      (timestamps_origin.empty() ? std::string() : " '" + timestamps_origin + "'") +
                      " are not increasing at frame " + std::to_string(frame.index) + " ('" +
                      frame.origin + "')");
    }
    width_ = frame.image.width;
    height_ = frame.image.height;
    last_timestamp_ns_ = frame.timestamp_ns;
    ++count_;
  }

 private:
  int64_t count_ = 0;
  int width_ = 0;
  int height_ = 0;
  TimestampNs last_timestamp_ns_ = 0;
};

// The fast path of png_gray8.h for a file named .png; false leaves the file to OpenCV.
bool ReadGray8Png(const std::string& file, Image* image) {
  std::string extension = std::filesystem::path(file).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
  if (extension != ".png") return false;
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamoff size = in.tellg();
  if (size <= 0) return false;
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) return false;
  return DecodeGray8Png(bytes, image);
}

class ImageListSource : public FrameSource {
 public:
  ImageListSource(std::vector<std::string> files, Clock clock, bool grayscale,
                  std::string description)
      : files_(std::move(files)),
        clock_(std::move(clock)),
        grayscale_(grayscale),
        description_(std::move(description)) {
    if (clock_.has_table() && clock_.table_size() != files_.size())
      throw IoError("timestamps '" + clock_.origin() + "' have " +
                    std::to_string(clock_.table_size()) + " entries for " +
                    std::to_string(files_.size()) + " images");
  }

  bool Next(RecordingFrame* frame) override {
    if (next_ >= static_cast<int64_t>(files_.size())) return false;
    const std::string& file = files_[next_];
    if (!ReadGray8Png(file, &frame->image)) {
      const cv::Mat mat = cv::imread(file, cv::IMREAD_UNCHANGED);
      if (mat.empty()) throw IoError("cannot read image '" + file + "' (frame " + std::to_string(next_) + ")");
      if (!ImageFromMat(mat, grayscale_, &depth_, &frame->image))
        throw IoError("image '" + file + "' has an unsupported pixel format");
      WarnOnceAboutDepth(description_, &depth_, &depth_warned_);
    }
    frame->index = next_;
    frame->origin = file;
    frame->timestamp_ns = clock_.At(next_);
    checks_.Check(*frame, clock_.origin());
    ++next_;
    return true;
  }
  int64_t frame_count() const override { return static_cast<int64_t>(files_.size()); }
  std::string description() const override { return description_; }

 private:
  std::vector<std::string> files_;
  Clock clock_;
  bool grayscale_;
  std::string description_;
  FrameChecks checks_;
  SixteenBitDepth depth_;
  bool depth_warned_ = false;
  int64_t next_ = 0;
};

class VideoSource : public FrameSource {
 public:
  VideoSource(const std::string& path, const FrameSourceOptions& options) : path_(path) {
    if (!capture_.open(path)) throw IoError("cannot open video '" + path + "'");
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    frame_count_ = static_cast<int64_t>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
    if (frame_count_ <= 0) frame_count_ = -1;
    clock_ = std::make_unique<Clock>(MakeClock(options, "", path, fps > 0.0 && fps < 1000.0 ? fps : 0.0));
    grayscale_ = options.grayscale;
  }

  bool Next(RecordingFrame* frame) override {
    cv::Mat mat;
    if (!capture_.read(mat) || mat.empty()) {
      WarnIfShort();
      return false;
    }
    frame->index = next_;
    frame->origin = path_ + "#" + std::to_string(next_);
    frame->timestamp_ns = clock_->At(next_);
    if (!ImageFromMat(mat, grayscale_, &depth_, &frame->image))
      throw IoError("video '" + path_ + "' frame " + std::to_string(next_) +
                    " has an unsupported pixel format");
    WarnOnceAboutDepth(description(), &depth_, &depth_warned_);
    checks_.Check(*frame, clock_->origin());
    ++next_;
    return true;
  }
  int64_t frame_count() const override { return frame_count_; }
  std::string description() const override { return "video '" + path_ + "'"; }

 private:
  // The container's frame count is an estimate for some codecs: a shortfall of more than
  // 2 % (and more than one frame) means a damaged or truncated file.
  void WarnIfShort() {
    if (warned_ || frame_count_ <= 0) return;
    warned_ = true;
    const int64_t missing = frame_count_ - next_;
    if (missing > 1 && missing > frame_count_ / 50)
      Log()->warn("video '{}' ended after {} frames but its container declares {}: the file may be truncated or damaged",
                  path_, next_, frame_count_);
  }

  std::string path_;
  cv::VideoCapture capture_;
  std::unique_ptr<Clock> clock_;
  bool grayscale_ = true;
  int64_t frame_count_ = -1;
  FrameChecks checks_;
  SixteenBitDepth depth_;
  bool depth_warned_ = false;
  int64_t next_ = 0;
  bool warned_ = false;
};

// EuRoC cam folder: data.csv (`#timestamp [ns],filename`) and data/.
std::unique_ptr<FrameSource> OpenEurocCam(const fs::path& cam_dir, const FrameSourceOptions& options) {
  const std::string csv = (cam_dir / "data.csv").string();
  std::vector<std::string> files;
  std::vector<TimestampNs> stamps;
  ForEachDataLine(csv, [&](const std::string& line, int line_number) {
    const size_t comma = line.find(',');
    if (comma == std::string::npos)
      throw IoError("'" + csv + "' line " + std::to_string(line_number) + ": expected 'timestamp,filename'");
    try {
      stamps.push_back(std::stoll(line.substr(0, comma)));
    } catch (const std::exception&) {
      throw IoError("'" + csv + "' line " + std::to_string(line_number) + ": bad timestamp");
    }
    std::string name = line.substr(comma + 1);
    name.erase(0, name.find_first_not_of(' '));
    files.push_back((cam_dir / "data" / name).string());
  });
  Clock clock(std::move(stamps), csv, 0.0);
  if (!options.timestamps_path.empty()) clock = Clock(ReadTimestampsFile(options.timestamps_path), options.timestamps_path, 0.0);
  return std::make_unique<ImageListSource>(std::move(files), std::move(clock), options.grayscale,
                                           "EuRoC camera '" + cam_dir.string() + "'");
}

std::optional<fs::path> FindEurocCamDir(const fs::path& dir) {
  for (const fs::path& candidate : {dir / "mav0" / "cam0", dir / "cam0", dir}) {
    if (fs::is_regular_file(candidate / "data.csv") && fs::is_directory(candidate / "data"))
      return candidate;
  }
  return std::nullopt;
}

}  // namespace

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& path,
                                             const FrameSourceOptions& options) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw IoError("input '" + path + "' does not exist");
  if (!fs::is_regular_file(status) && !fs::is_directory(status))
    throw IoError("input '" + path + "' is " + FileKindName(status) +
                  ": MonoTag reads a video file, an image, an image folder, a EuRoC folder or a recording folder");
  if (fs::is_regular_file(status)) {
    if (IsImageFile(path)) {
      // A single image has no timing to speak of: timestamp 0, no warning.
      return std::make_unique<ImageListSource>(std::vector<std::string>{path}, Clock({}, "", 1.0), options.grayscale,
                                               "image '" + path + "'");
    }
    return std::make_unique<VideoSource>(path, options);
  }
  if (const auto cam_dir = FindEurocCamDir(path)) return OpenEurocCam(*cam_dir, options);
  std::vector<std::string> files = ListImages(path);
  if (files.empty()) throw IoError("folder '" + path + "' holds no images");
  const std::string stamps = (fs::path(path) / "timestamps.txt").string();
  return std::make_unique<ImageListSource>(std::move(files), MakeClock(options, stamps, path, 0.0),
                                           options.grayscale, "image folder '" + path + "'");
}

Recording OpenRecording(const std::string& path, const FrameSourceOptions& options_in,
                        const std::string& calibration_path) {
  Recording recording;
  recording.path = path;
  FrameSourceOptions options = options_in;
  const fs::path root(path);
  const fs::path manifest = root / "recording.json";
  if (fs::is_regular_file(manifest)) {
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(ReadTextFile(manifest.string()));
    } catch (const nlohmann::json::exception& error) {
      throw ConfigError("'" + manifest.string() + "' is not valid JSON: " + error.what());
    }
    if (!json.is_object()) throw ConfigError("'" + manifest.string() + "' must hold a JSON object");
    // A misspelt key ("timestamp", "calib") would silently fall back to a default.
    static const std::set<std::string> kKeys = {"schema", "video", "timestamps", "camera", "markers", "fps", "synthetic"};
    for (const auto& item : json.items()) {
      if (!kKeys.count(item.key()))
        throw ConfigError("'" + manifest.string() + "': unknown key '" + item.key() +
                          "' (known: schema, video, timestamps, camera, markers, fps, synthetic)");
    }
    const auto field = [&](const char* name) -> std::string {
      if (!json.contains(name)) return "";
      if (!json[name].is_string())
        throw ConfigError("'" + manifest.string() + "': field '" + name + "' must be a string");
      return json[name].get<std::string>();
    };
    if (field("schema").rfind("monotag.recording/", 0) != 0)
      throw ConfigError("'" + manifest.string() + "': field 'schema' must be monotag.recording/1");
    const std::string video = field("video");
    if (video.empty()) throw ConfigError("'" + manifest.string() + "': field 'video' is missing");
    if (json.contains("fps")) {
      if (!json["fps"].is_number() || !(json["fps"].get<double>() > 0.0))
        throw ConfigError("'" + manifest.string() + "': field 'fps' must be a positive number");
      options.fallback_fps = json["fps"].get<double>();
    }
    if (options.timestamps_path.empty() && !field("timestamps").empty())
      options.timestamps_path = (root / field("timestamps")).string();
    recording.frames = OpenFrameSource((root / video).string(), options);
    if (!field("camera").empty() && calibration_path.empty())
      recording.camera = ReadCalibration((root / field("camera")).string());
    if (!field("markers").empty()) recording.markers_path = (root / field("markers")).string();
    if (fs::is_directory(root / "gt")) recording.ground_truth_dir = (root / "gt").string();
  } else {
    recording.frames = OpenFrameSource(path, options);
    if (const auto cam_dir = fs::is_directory(path) ? FindEurocCamDir(path) : std::nullopt) {
      if (calibration_path.empty() && fs::is_regular_file(*cam_dir / "sensor.yaml"))
        recording.camera = ReadCalibration((*cam_dir / "sensor.yaml").string());
    }
  }
  if (!calibration_path.empty()) recording.camera = ReadCalibration(calibration_path);
  return recording;
}

}  // namespace monotag
