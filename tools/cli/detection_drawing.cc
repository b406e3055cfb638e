#include "detection_drawing.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "video_sink.h"

namespace monotag::cli {
namespace fs = std::filesystem;

class AnnotationWriter::Impl {
 public:
  Impl(std::string path, bool single_image) : path_(std::move(path)) {
    const std::string ext = fs::path(path_).extension().string();
    mode_ = (ext == ".png" || ext == ".jpg") ? kImage : (ext == ".avi" || ext == ".mp4") ? kVideo : kFolder;
    if (mode_ == kImage && !single_image)
      throw ConfigError("--annotate '" + path_ + "' is one image but the input has several frames (give a folder or .avi)");
    if (mode_ == kFolder) fs::create_directories(path_);
    if (mode_ == kVideo) video_ = std::make_unique<VideoSink>(path_);
  }

  void Write(int64_t frame, TimestampNs timestamp_ns, const Image& image, const std::vector<MarkerDetection>& detections) {
    cv::Mat canvas;
    const cv::Mat gray(image.height, image.width, image.channels == 1 ? CV_8UC1 : CV_8UC3,
                       const_cast<uint8_t*>(image.pixels.data()));
    if (image.channels == 1) cv::cvtColor(gray, canvas, cv::COLOR_GRAY2BGR); else canvas = gray.clone();
    for (const MarkerDetection& d : detections) {
      std::vector<cv::Point> polygon;
      for (const auto& c : d.corners_px) polygon.emplace_back(cvRound(c.x() * 16), cvRound(c.y() * 16));
      cv::polylines(canvas, polygon, true, cv::Scalar(0, 220, 0), 1, cv::LINE_AA, 4);
      cv::circle(canvas, polygon[0], 3 * 16, cv::Scalar(0, 0, 255), 1, cv::LINE_AA, 4);  // corner 0 (top-left)
      cv::putText(canvas, std::to_string(d.id), cv::Point(cvRound(d.corners_px[0].x()), cvRound(d.corners_px[0].y()) - 4),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 80, 0), 1, cv::LINE_AA);
    }
    if (mode_ == kVideo) {
      video_->Write(canvas, timestamp_ns);
      return;
    }
    std::string path = path_;
    if (mode_ == kFolder) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(frame));
      path = (fs::path(path_) / name).string();
    }
    std::vector<uint8_t> encoded;
    cv::imencode(fs::path(path).extension().string(), canvas, encoded);
    WriteFileAtomically(path, std::string(encoded.begin(), encoded.end()));
  }

  void Finish() {
    if (video_) video_->Close();
  }

 private:
  enum Mode { kImage, kVideo, kFolder };
  std::string path_;
  Mode mode_;
  std::unique_ptr<VideoSink> video_;
};

AnnotationWriter::AnnotationWriter(std::string path, bool single_image)
    : impl_(new Impl(std::move(path), single_image)) {}
AnnotationWriter::~AnnotationWriter() { delete impl_; }
void AnnotationWriter::Write(int64_t frame, TimestampNs timestamp_ns, const Image& image,
                             const std::vector<MarkerDetection>& detections) {
  impl_->Write(frame, timestamp_ns, image, detections);
}
void AnnotationWriter::Finish() { impl_->Finish(); }

}  // namespace monotag::cli
