// The `aruco` plugin: OpenCV 4.6 contrib aruco, any predefined dictionary.
#include <opencv2/aruco.hpp>

#include <algorithm>

#include "builtin_detectors.h"
#include "fast_square_detection.h"
#include "monotag/core/errors.h"
#include "monotag/core/option_list.h"
#include "monotag/frontend/corner_refinement.h"
#include "monotag/frontend/marker_dictionary.h"

namespace monotag {
namespace {

struct ArucoOptions {
  std::string dictionary = "DICT_4X4_50";
  // none | subpix | contour | apriltag (OpenCV's modes) | edge_fit (none + our edge-line fit)
  std::string corner_refinement = "edge_fit";
  // default: OpenCV's detector; aruco3: OpenCV's ArUco3 mode; fast: our reduced-image
  // quad search with full-resolution decoding (fast_square_detection.h); auto: fast for
  // images wider than fast_segmentation_width (with edge_fit or no refinement), else default
  std::string mode = "auto";
  double perspective_remove_pixel_per_cell = 8;  // 4 by default in OpenCV: misses 20-45 px markers
  double perspective_remove_ignored_margin_per_cell = 0.25;
  int adaptive_thresh_win_size_min = 3;
  int adaptive_thresh_win_size_max = 23;
  int adaptive_thresh_win_size_step = 10;
  double min_marker_perimeter_rate = 0.03;
  double error_correction_rate = 0.6;
  double min_side_length_canonical_img = 24;  // aruco3 mode; OpenCV's 32 lost 35 px markers on desk_loop
  double min_marker_length_ratio_original_img = 0.0;  // aruco3 mode
  int fast_segmentation_width = 960;
  int fast_threshold_window = 5;  // full-resolution pixels
  double fast_threshold_offset = 7;

  nlohmann::json ToJson() const { return OptionsToJson(*this); }

  static ArucoOptions FromJson(const nlohmann::json& json) {
    ArucoOptions o;
    ReadOptions(json, "aruco", &o);
    std::string error;
    if (!OptionsAreValid(o, "aruco", &error)) throw ConfigError(error);
    if (!OpenCvDictionaryId(o.dictionary)) MarkerDictionarySize(o.dictionary);  // throws, listing names
    static const char* kModes[] = {"none", "subpix", "contour", "apriltag", "edge_fit"};
    if (std::find(std::begin(kModes), std::end(kModes), o.corner_refinement) == std::end(kModes))
      throw ConfigError("aruco.corner_refinement: '" + o.corner_refinement +
                        "' is not one of none, subpix, contour, apriltag, edge_fit");
    if (o.mode != "auto" && o.mode != "default" && o.mode != "aruco3" && o.mode != "fast")
      throw ConfigError("aruco.mode: '" + o.mode + "' is not one of auto, default, aruco3, fast");
    if (o.mode == "fast" && o.corner_refinement != "edge_fit" && o.corner_refinement != "none")
      throw ConfigError("aruco.corner_refinement: mode fast refines by edge_fit or not at all (none), not by '" +
                        o.corner_refinement + "'");
    if (o.fast_threshold_window % 2 == 0)
      throw ConfigError("aruco.fast_threshold_window must be odd, got " + std::to_string(o.fast_threshold_window));
    if (o.adaptive_thresh_win_size_max < o.adaptive_thresh_win_size_min)
      throw ConfigError("aruco.adaptive_thresh_win_size_max must be >= adaptive_thresh_win_size_min");
    return o;
  }
};

// Config section `aruco`.
template <typename V>
void DeclareFields(V& v, ArucoOptions& o) {
  v.Field("dictionary", o.dictionary, AnyValue(), "", "OpenCV dictionary name (set from markers.json unless given)");
  v.Field("corner_refinement", o.corner_refinement, AnyValue(), "",
          "edge_fit (edge-line fit), none, subpix, contour or apriltag");
  v.Field("mode", o.mode, AnyValue(), "",
          "auto (fast above fast_segmentation_width), default, aruco3 (OpenCV's ArUco3) or fast (quads on a reduced image)");
  v.Field("perspective_remove_pixel_per_cell", o.perspective_remove_pixel_per_cell, AtLeast(1), "px",
          "pixels per cell when decoding (OpenCV's 4 misses 20-45 px markers)");
  v.Field("perspective_remove_ignored_margin_per_cell", o.perspective_remove_ignored_margin_per_cell, Between(0, 0.5), "",
          "cell margin ignored when decoding");
  v.Field("adaptive_thresh_win_size_min", o.adaptive_thresh_win_size_min, AtLeast(3), "px",
          "smallest adaptive-threshold window");
  v.Field("adaptive_thresh_win_size_max", o.adaptive_thresh_win_size_max, AtLeast(3), "px",
          "largest adaptive-threshold window");
  v.Field("adaptive_thresh_win_size_step", o.adaptive_thresh_win_size_step, AtLeast(1), "px",
          "adaptive-threshold window step");
  v.Field("min_marker_perimeter_rate", o.min_marker_perimeter_rate, Positive(), "",
          "smallest marker perimeter / image diagonal");
  v.Field("error_correction_rate", o.error_correction_rate, Between(0, 1), "",
          "share of the dictionary's correctable bits used");
  v.Field("min_side_length_canonical_img", o.min_side_length_canonical_img, Positive(), "px",
          "aruco3 mode: marker side on the reduced image, at least");
  v.Field("min_marker_length_ratio_original_img", o.min_marker_length_ratio_original_img, Between(0, 1), "",
          "aruco3 mode: marker side / image side, at least");
  v.Field("fast_segmentation_width", o.fast_segmentation_width, AtLeast(64), "px",
          "fast mode: width of the image quads are searched on");
  v.Field("fast_threshold_window", o.fast_threshold_window, AtLeast(3), "px",
          "fast mode: threshold window at full resolution (odd)");
  v.Field("fast_threshold_offset", o.fast_threshold_offset, AnyValue(), "grey levels",
          "fast mode: threshold offset below the local mean");
}

class ArucoDetector : public MarkerDetector {
 public:
  explicit ArucoDetector(const ArucoOptions& options)
      : options_(options),
        dictionary_(cv::aruco::getPredefinedDictionary(*OpenCvDictionaryId(options.dictionary))),
        params_(cv::aruco::DetectorParameters::create()) {
    params_->perspectiveRemovePixelPerCell = static_cast<int>(options.perspective_remove_pixel_per_cell);
    params_->perspectiveRemoveIgnoredMarginPerCell = options.perspective_remove_ignored_margin_per_cell;
    params_->adaptiveThreshWinSizeMin = options.adaptive_thresh_win_size_min;
    params_->adaptiveThreshWinSizeMax = options.adaptive_thresh_win_size_max;
    params_->adaptiveThreshWinSizeStep = options.adaptive_thresh_win_size_step;
    params_->minMarkerPerimeterRate = options.min_marker_perimeter_rate;
    params_->errorCorrectionRate = options.error_correction_rate;
    params_->useAruco3Detection = options.mode == "aruco3";
    fast_.segmentation_width = options.fast_segmentation_width;
    fast_.threshold_window = options.fast_threshold_window;
    fast_.threshold_offset = options.fast_threshold_offset;
    fast_.min_marker_perimeter_rate = options.min_marker_perimeter_rate;
    fast_.error_correction_rate = options.error_correction_rate;
    fast_.edge_fit = options.corner_refinement == "edge_fit";
    params_->minSideLengthCanonicalImg = static_cast<int>(options.min_side_length_canonical_img);
    params_->minMarkerLengthRatioOriginalImg = static_cast<float>(options.min_marker_length_ratio_original_img);
    const std::string& mode = options.corner_refinement;
    params_->cornerRefinementMethod = mode == "subpix"     ? cv::aruco::CORNER_REFINE_SUBPIX
                                      : mode == "contour"  ? cv::aruco::CORNER_REFINE_CONTOUR
                                      : mode == "apriltag" ? cv::aruco::CORNER_REFINE_APRILTAG
                                                           : cv::aruco::CORNER_REFINE_NONE;
  }

  std::vector<MarkerDetection> Detect(const Image& gray) override {
    MONOTAG_CHECK(gray.channels == 1, "aruco plugin needs a gray image");
    const bool fast = options_.mode == "fast" ||
                      (options_.mode == "auto" && gray.width > options_.fast_segmentation_width &&
                       (options_.corner_refinement == "edge_fit" || options_.corner_refinement == "none"));
    if (fast) {
      std::vector<MarkerDetection> detections = DetectSquaresFast(gray, *dictionary_, fast_, &fast_workspace_);
      SortDetections(&detections);
      return detections;
    }
    const cv::Mat mat(gray.height, gray.width, CV_8UC1, const_cast<uint8_t*>(gray.pixels.data()));
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(mat, dictionary_, corners, ids, params_);
    // OpenCV's AprilTag refinement keeps AprilTag's +0.5 px pixel convention (measured
    // +0.42/+0.43 px on exact renders, benchmarks/RESULTS.md): convert to pixel centres.
    const double offset = options_.corner_refinement == "apriltag" ? -0.5 : 0.0;
    std::vector<MarkerDetection> detections;
    for (size_t i = 0; i < ids.size(); ++i) {
      MarkerDetection d;
      d.id = ids[i];
      for (int k = 0; k < 4; ++k) d.corners_px[k] = Eigen::Vector2d(corners[i][k].x + offset, corners[i][k].y + offset);
      if (options_.corner_refinement == "edge_fit") {
        EdgeFitOptions fit;
        fit.cells = dictionary_->markerSize + 2;
        RefineCornersByEdgeFit(gray, &d.corners_px, fit);
      }
      detections.push_back(d);
    }
    SortDetections(&detections);
    return detections;
  }

  std::string name() const override { return "aruco"; }
  std::string dictionary() const override { return options_.dictionary; }
  nlohmann::json config() const override { return options_.ToJson(); }

 private:
  ArucoOptions options_;
  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  cv::Ptr<cv::aruco::DetectorParameters> params_;
  FastSquareOptions fast_;
  FastSquareWorkspace fast_workspace_;
};

}  // namespace

std::vector<OptionInfo> ArucoOptionList() { return ListOptions(ArucoOptions(), "aruco"); }

std::unique_ptr<MarkerDetector> CreateArucoDetector(const nlohmann::json& config) {
  return std::make_unique<ArucoDetector>(ArucoOptions::FromJson(config.is_null() ? nlohmann::json::object() : config));
}

}  // namespace monotag
