#include "video_sink.h"

#include <filesystem>
#include <opencv2/videoio.hpp>
#include <optional>

#include "monotag/core/errors.h"

namespace monotag::cli {
namespace fs = std::filesystem;

class VideoSink::Impl {
 public:
  Impl(std::string path, double fps) : path_(std::move(path)), fps_(fps) {
    const std::string ext = fs::path(path_).extension().string();
    if (ext != ".avi" && ext != ".mp4") throw ConfigError("video '" + path_ + "': give a .avi or .mp4 file name");
    fourcc_ = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G') : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    temporary_ = (fs::path(path_).parent_path() / ("." + fs::path(path_).stem().string() + ".partial" + ext)).string();
  }

  void Write(const cv::Mat& frame, TimestampNs timestamp_ns) {
    if (!writer_.isOpened()) {
      if (fps_ <= 0.0 && !first_) {
        first_ = frame.clone();
        first_ns_ = timestamp_ns;
        return;
      }
      if (fps_ <= 0.0) fps_ = timestamp_ns > first_ns_ ? 1.0 / NsToSeconds(timestamp_ns - first_ns_) : 30.0;
      Open(frame.size());
    }
    writer_.write(frame);
    ++frames_;
  }

  void Close(double fallback_fps) {
    if (first_ && !writer_.isOpened()) {  // a single frame
      if (fps_ <= 0.0) fps_ = fallback_fps;
      Open(first_->size());
    }
    if (!writer_.isOpened()) return;
    writer_.release();
    std::error_code ec;
    fs::rename(temporary_, path_, ec);
    if (ec) throw IoError("cannot move the video into place at '" + path_ + "': " + ec.message());
  }

  double fps() const { return fps_; }
  int64_t frames() const { return frames_; }
  ~Impl() {
    if (writer_.isOpened()) {
      writer_.release();
      std::error_code ec;
      fs::remove(temporary_, ec);  // our own temporary: an unfinished video is not kept
    }
  }

 private:
  void Open(const cv::Size& size) {
    if (!writer_.open(temporary_, fourcc_, fps_, size)) throw IoError("cannot write video '" + path_ + "'");
    if (first_) {
      writer_.write(*first_);
      ++frames_;
      first_.reset();
    }
  }

  std::string path_, temporary_;
  double fps_;
  int fourcc_ = 0;
  cv::VideoWriter writer_;
  std::optional<cv::Mat> first_;
  TimestampNs first_ns_ = 0;
  int64_t frames_ = 0;
};

VideoSink::VideoSink(std::string path, double fps) : impl_(std::make_unique<Impl>(std::move(path), fps)) {}
VideoSink::~VideoSink() = default;
void VideoSink::Write(const cv::Mat& frame, TimestampNs timestamp_ns) { impl_->Write(frame, timestamp_ns); }
void VideoSink::Close(double fallback_fps) { impl_->Close(fallback_fps); }
double VideoSink::fps() const { return impl_->fps(); }
int64_t VideoSink::frames() const { return impl_->frames(); }

}  // namespace monotag::cli
