#include "trajectory_plot.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag::cli {

void WriteTopDownPlot(const eval::EvalReport& report, const std::string& path) {
  constexpr int kSize = 800, kMargin = 50;
  double min_x = 1e18, max_x = -1e18, min_y = 1e18, max_y = -1e18;
  for (const auto& map : report.maps) {
    for (const auto* points : {&map.reference_positions, &map.aligned_positions}) {
      for (const auto& p : *points) {
        min_x = std::min(min_x, p.x());
        max_x = std::max(max_x, p.x());
        min_y = std::min(min_y, p.y());
        max_y = std::max(max_y, p.y());
      }
    }
  }
  const double span = std::max({max_x - min_x, max_y - min_y, 1e-3});
  const double scale = (kSize - 2 * kMargin) / span;
  auto to_pixel = [&](const Eigen::Vector3d& p) {
    return cv::Point(cvRound(kMargin + (p.x() - min_x) * scale),
                     cvRound(kSize - kMargin - (p.y() - min_y) * scale));
  };
  cv::Mat canvas(kSize, kSize, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[] = {{200, 80, 0}, {0, 140, 255}, {40, 160, 40}, {180, 0, 180}, {0, 0, 200}};
  for (size_t m = 0; m < report.maps.size(); ++m) {
    const auto& map = report.maps[m];
    for (size_t i = 1; i < map.reference_positions.size(); ++i)
      cv::line(canvas, to_pixel(map.reference_positions[i - 1]), to_pixel(map.reference_positions[i]),
               cv::Scalar(150, 150, 150), 3, cv::LINE_AA);
    const cv::Scalar colour = colours[m % 5];
    for (size_t i = 1; i < map.aligned_positions.size(); ++i)
      cv::line(canvas, to_pixel(map.aligned_positions[i - 1]), to_pixel(map.aligned_positions[i]), colour, 1,
               cv::LINE_AA);
    char label[160];
    std::snprintf(label, sizeof(label), "%s (%s): %d frames, ATE %.4f m", map.map_id.c_str(), map.align.c_str(),
                  map.frames, map.ate_rmse_m);
    cv::putText(canvas, label, cv::Point(10, 22 + 20 * static_cast<int>(m)), cv::FONT_HERSHEY_SIMPLEX, 0.5, colour,
                1, cv::LINE_AA);
  }
  cv::putText(canvas, "grey: reference (top view, x right, y up)", cv::Point(10, kSize - 12),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(100, 100, 100), 1, cv::LINE_AA);
  char bar[64];
  std::snprintf(bar, sizeof(bar), "%.3g m", span / 4);
  cv::line(canvas, cv::Point(kSize - kMargin - static_cast<int>(span / 4 * scale), kSize - 20),
           cv::Point(kSize - kMargin, kSize - 20), cv::Scalar(0, 0, 0), 2);
  cv::putText(canvas, bar, cv::Point(kSize - kMargin - 60, kSize - 28), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", canvas, png)) throw IoError("cannot encode plot '" + path + "'");
  WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace monotag::cli
