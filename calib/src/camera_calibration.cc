#include "monotag/calib/camera_calibration.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <opencv2/calib3d.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/logging.h"

namespace monotag::calib {
namespace {

struct Solution {
  std::optional<Camera> camera;
  std::vector<double> view_rms_px;  // per solved view
  double rms_px = 0.0;
};

// One calibration over `views` (all usable) with OpenCV's solver for the model.
Solution Solve(const std::vector<const NamedView*>& views, const CameraCalibrationOptions& options) {
  const cv::Size size(views.front()->width, views.front()->height);
  std::vector<std::vector<cv::Point3d>> object(views.size());
  std::vector<std::vector<cv::Point2d>> image(views.size());
  for (size_t v = 0; v < views.size(); ++v)
    for (size_t i = 0; i < views[v]->view.pixels.size(); ++i) {
      const Eigen::Vector3d& p = views[v]->view.points_m[i];
      object[v].emplace_back(p.x(), p.y(), p.z());
      image[v].emplace_back(views[v]->view.pixels[i].x(), views[v]->view.pixels[i].y());
    }
  cv::Mat k, d;
  std::vector<cv::Mat> rvecs, tvecs;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
  CameraModelType model = CameraModelType::kRadTan;
  if (options.model == "fisheye") {
    model = CameraModelType::kFisheye;
    cv::fisheye::calibrate(object, image, size, k, d, rvecs, tvecs,
                           cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW, criteria);
  } else {
    std::vector<std::vector<cv::Point3f>> object_f(views.size());
    std::vector<std::vector<cv::Point2f>> image_f(views.size());
    for (size_t v = 0; v < views.size(); ++v) {
      for (const auto& p : object[v]) object_f[v].emplace_back(p);
      for (const auto& p : image[v]) image_f[v].emplace_back(p);
    }
    int flags = 0;
    if (options.model == "pinhole") {
      model = CameraModelType::kPinhole;
      flags = cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
    } else if (options.fix_k3) {
      flags = cv::CALIB_FIX_K3;
    }
    cv::calibrateCamera(object_f, image_f, size, k, d, rvecs, tvecs, flags, criteria);
  }
  k.convertTo(k, CV_64F);
  d.convertTo(d, CV_64F);
  Solution solution;
  double total = 0.0;
  size_t count = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point2d> projected;
    if (model == CameraModelType::kFisheye)
      cv::fisheye::projectPoints(object[v], projected, rvecs[v], tvecs[v], k, d);
    else
      cv::projectPoints(object[v], rvecs[v], tvecs[v], k, d, projected);
    double sum = 0.0;
    for (size_t i = 0; i < projected.size(); ++i) {
      const cv::Point2d e = projected[i] - image[v][i];
      sum += e.dot(e);
    }
    solution.view_rms_px.push_back(std::sqrt(sum / projected.size()));
    total += sum;
    count += projected.size();
  }
  solution.rms_px = std::sqrt(total / count);
  std::vector<double> params = {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2)};
  const double* coefficients = d.ptr<double>();
  if (model == CameraModelType::kRadTan) params.insert(params.end(), coefficients, coefficients + 5);
  if (model == CameraModelType::kFisheye) params.insert(params.end(), coefficients, coefficients + 4);
  try {
    solution.camera = Camera(model, size.width, size.height, params);
  } catch (const ConfigError& error) {
    throw RunError(std::string("calibration: the solved camera is not usable: ") + error.what());
  }
  return solution;
}

}  // namespace

CameraCalibrationResult CalibrateCamera(const std::vector<NamedView>& views, const CameraCalibrationOptions& options) {
  if (options.model != "pinhole" && options.model != "radtan" && options.model != "fisheye")
    throw ConfigError("calibration: model '" + options.model + "' is not pinhole, radtan or fisheye");
  std::vector<CalibrationViewReport> reports;
  std::vector<const NamedView*> usable;
  std::vector<size_t> report_of;  // index in result.views of each usable view
  for (const NamedView& view : views) {
    CalibrationViewReport report;
    report.name = view.name;
    report.corners = static_cast<int>(view.view.pixels.size());
    if (view.view.pixels.empty()) {
      report.reason = "board_not_found";
    } else if (!usable.empty() && (view.width != usable.front()->width || view.height != usable.front()->height)) {
      throw ConfigError("calibration: image '" + view.name + "' is " + std::to_string(view.width) + "x" +
                        std::to_string(view.height) + ", '" + usable.front()->name + "' is " +
                        std::to_string(usable.front()->width) + "x" + std::to_string(usable.front()->height) +
                        ": one calibration needs one image size");
    } else {
      usable.push_back(&view);
      report_of.push_back(reports.size());
    }
    reports.push_back(report);
  }
  if (static_cast<int>(usable.size()) < options.min_views)
    throw ConfigError("calibration: the board was found in " + std::to_string(usable.size()) + " of " +
                      std::to_string(views.size()) + " images, at least " + std::to_string(options.min_views) +
                      " are needed");

  Solution solution = Solve(usable, options);
  std::vector<double> sorted = solution.view_rms_px;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double limit = std::max(options.outlier_factor * sorted[sorted.size() / 2], options.outlier_floor_px);
  std::vector<const NamedView*> kept;
  std::vector<size_t> kept_reports;
  for (size_t v = 0; v < usable.size(); ++v) {
    CalibrationViewReport& report = reports[report_of[v]];
    report.rms_px = solution.view_rms_px[v];
    if (solution.view_rms_px[v] > limit) {
      report.reason = "outlier";
      Log()->warn("calibration: view '{}' dropped: {:.2f} px RMS against a limit of {:.2f} px", report.name,
                  solution.view_rms_px[v], limit);
    } else {
      kept.push_back(usable[v]);
      kept_reports.push_back(report_of[v]);
    }
  }
  if (kept.size() != usable.size()) {
    if (static_cast<int>(kept.size()) < options.min_views)
      throw ConfigError("calibration: " + std::to_string(usable.size() - kept.size()) +
                        " outlier views leave " + std::to_string(kept.size()) + ", at least " +
                        std::to_string(options.min_views) + " are needed");
    solution = Solve(kept, options);
  }
  CameraCalibrationResult result(*solution.camera);
  result.rms_px = solution.rms_px;
  result.views = std::move(reports);
  const int cells_x = std::max(1, options.coverage_cells_x), cells_y = std::max(1, options.coverage_cells_y);
  result.coverage_counts.assign(static_cast<size_t>(cells_x) * cells_y, 0);
  for (size_t v = 0; v < kept.size(); ++v) {
    CalibrationViewReport& report = result.views[kept_reports[v]];
    report.used = true;
    report.rms_px = solution.view_rms_px[v];
    for (const Eigen::Vector2d& pixel : kept[v]->view.pixels) {
      const int cx = std::clamp(static_cast<int>(pixel.x() * cells_x / kept[v]->width), 0, cells_x - 1);
      const int cy = std::clamp(static_cast<int>(pixel.y() * cells_y / kept[v]->height), 0, cells_y - 1);
      ++result.coverage_counts[static_cast<size_t>(cy) * cells_x + cx];
    }
  }
  result.coverage = static_cast<double>(std::count_if(result.coverage_counts.begin(), result.coverage_counts.end(),
                                                      [](int c) { return c > 0; })) /
                    result.coverage_counts.size();
  return result;
}

}  // namespace monotag::calib
