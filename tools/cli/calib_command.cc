#include "calib_command.h"

#include "id_list.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "monotag/calib/camera_calibration.h"
#include "monotag/calib/constellation_calibration.h"
#include "monotag/core/json_geometry.h"
#include "monotag/frontend/marker_dictionary.h"
#include "monotag/frontend/recording.h"
#include "monotag/plugins/detector_registry.h"
#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/core/output_guard.h"
#include "monotag/frontend/calibration_io.h"
#include "monotag/frontend/kalibr_camchain.h"

namespace monotag::cli {
namespace {
namespace fs = std::filesystem;

struct CalibCameraArgs {
  std::vector<std::string> images;
  std::string squares = "5x7";
  calib::BoardSpec board;
  calib::CameraCalibrationOptions options;
  std::string out;
  std::string kalibr;
  std::string json;
  std::string coverage;
  bool force = false;
};

bool IsImageFile(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

// Files as given; a folder stands for its image files in name order.
std::vector<std::string> ExpandImages(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const std::string& input : inputs) {
    if (fs::is_directory(input)) {
      std::vector<std::string> found;
      for (const auto& entry : fs::directory_iterator(input))
        if (entry.is_regular_file() && IsImageFile(entry.path())) found.push_back(entry.path().string());
      std::sort(found.begin(), found.end());
      if (found.empty()) throw IoError("calib: folder '" + input + "' holds no image files");
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(input)) {
      files.push_back(input);
    } else {
      throw IoError("calib: image '" + input + "' does not exist");
    }
  }
  return files;
}

nlohmann::json ReportJson(const CalibCameraArgs& args, const calib::CameraCalibrationResult& result) {
  const Camera& camera = result.camera;
  nlohmann::json views = nlohmann::json::array();
  for (const calib::CalibrationViewReport& v : result.views) {
    nlohmann::json view = {{"image", v.name}, {"corners", v.corners}, {"used", v.used}};
    view["rms_px"] = v.corners > 0 ? nlohmann::json(v.rms_px) : nlohmann::json(nullptr);
    view["reason"] = v.used ? nlohmann::json(nullptr) : nlohmann::json(v.reason);
    views.push_back(view);
  }
  return {{"schema", "monotag.camera_calibration/1"},
          {"model", args.options.model},
          {"board",
           {{"type", args.board.type},
            {"squares", {args.board.squares_x, args.board.squares_y}},
            {"square_m", args.board.square_m},
            {"marker_m", args.board.type == "charuco" ? nlohmann::json(args.board.marker_m) : nlohmann::json(nullptr)},
            {"dictionary",
             args.board.type == "charuco" ? nlohmann::json(args.board.dictionary) : nlohmann::json(nullptr)}}},
          {"rms_px", result.rms_px},
          {"image_width", camera.width()},
          {"image_height", camera.height()},
          {"camera_matrix", {camera.fx(), 0.0, camera.cx(), 0.0, camera.fy(), camera.cy(), 0.0, 0.0, 1.0}},
          {"distortion_coefficients", camera.distortion()},
          {"views_used", std::count_if(result.views.begin(), result.views.end(), [](const auto& v) { return v.used; })},
          {"views", views},
          {"coverage", result.coverage},
          {"coverage_grid",
           {{"cells_x", args.options.coverage_cells_x},
            {"cells_y", args.options.coverage_cells_y},
            {"corners", result.coverage_counts}}}};
}

// The image area with the corners of every view used, one colour per view, over the
// coverage grid (cells without a corner shaded): where the calibration has no evidence.
void WriteCoveragePicture(const std::string& path, const std::vector<calib::NamedView>& views,
                          const calib::CameraCalibrationResult& result, const calib::CameraCalibrationOptions& options) {
  const int width = result.camera.width(), height = result.camera.height();
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int cells_x = options.coverage_cells_x, cells_y = options.coverage_cells_y;
  for (int cy = 0; cy < cells_y; ++cy)
    for (int cx = 0; cx < cells_x; ++cx) {
      const cv::Rect cell(cx * width / cells_x, cy * height / cells_y, width / cells_x, height / cells_y);
      if (result.coverage_counts[static_cast<size_t>(cy) * cells_x + cx] == 0)
        cv::rectangle(canvas, cell, cv::Scalar(200, 200, 235), cv::FILLED);
      cv::rectangle(canvas, cell, cv::Scalar(160, 160, 160), 1);
    }
  for (size_t v = 0; v < views.size(); ++v) {
    if (!result.views[v].used) continue;
    cv::Mat hue(1, 1, CV_8UC3, cv::Scalar(static_cast<int>(v * 37 % 180), 220, 200));
    cv::cvtColor(hue, hue, cv::COLOR_HSV2BGR);
    const cv::Vec3b colour = hue.at<cv::Vec3b>(0, 0);
    for (const Eigen::Vector2d& p : views[v].view.pixels)
      cv::circle(canvas, cv::Point(cvRound(p.x()), cvRound(p.y())), 3, cv::Scalar(colour[0], colour[1], colour[2]),
                 cv::FILLED, cv::LINE_AA);
  }
  std::vector<uchar> png;
  cv::imencode(".png", canvas, png);
  WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

void RunCalibCamera(CalibCameraArgs args) {
  calib::ParseSquares(args.squares, &args.board);
  args.board.Validate();
  for (const std::string* path : {&args.out, &args.kalibr, &args.json, &args.coverage}) RefuseToOverwrite(*path, args.force);
  if (args.options.model == "radtan" && !args.kalibr.empty() && !args.options.fix_k3) {
    Log()->info("calib: --kalibr asks for Kalibr's 4-coefficient radtan: k3 is fixed at 0");
    args.options.fix_k3 = true;
  }
  std::vector<calib::NamedView> views;
  for (const std::string& file : ExpandImages(args.images)) {
    const cv::Mat gray = cv::imread(file, cv::IMREAD_GRAYSCALE);
    if (gray.empty()) throw IoError("calib: cannot read image '" + file + "'");
    Image image(gray.cols, gray.rows, 1);
    for (int y = 0; y < gray.rows; ++y) std::copy(gray.ptr(y), gray.ptr(y) + gray.cols, image.pixels.begin() + y * gray.cols);
    calib::NamedView view;
    view.name = file;
    view.width = gray.cols;
    view.height = gray.rows;
    view.view = calib::DetectBoard(image, args.board);
    if (view.view.pixels.empty()) Log()->warn("calib: no {} board found in '{}'", args.board.type, file);
    views.push_back(std::move(view));
  }
  const calib::CameraCalibrationResult result = calib::CalibrateCamera(views, args.options);
  std::printf("%-40s %8s %10s  %s\n", "image", "corners", "rms px", "used");
  for (const calib::CalibrationViewReport& v : result.views)
    std::printf("%-40s %8d %10.3f  %s\n", fs::path(v.name).filename().string().c_str(), v.corners, v.rms_px,
                v.used ? "yes" : v.reason.c_str());
  const Camera& c = result.camera;
  std::printf("%s %dx%d: fx %.3f fy %.3f cx %.3f cy %.3f, RMS %.3f px, coverage %.0f %% of the image grid\n",
              args.options.model.c_str(), c.width(), c.height(), c.fx(), c.fy(), c.cx(), c.cy(), result.rms_px,
              100.0 * result.coverage);
  if (result.coverage < 0.5)
    Log()->warn("calib: the corners cover {:.0f} % of the image grid: the distortion far from them is a guess "
                "(photograph the board near the corners and edges too)",
                100.0 * result.coverage);
  WriteCalibrationYaml(args.out, c);
  if (!args.kalibr.empty()) WriteKalibrCamchain(args.kalibr, c);
  if (!args.json.empty()) WriteFileAtomically(args.json, ReportJson(args, result).dump(2) + "\n");
  if (!args.coverage.empty()) WriteCoveragePicture(args.coverage, views, result, args.options);
}

struct CalibConstellationArgs {
  std::string input;
  std::string calib;
  std::string dictionary = "DICT_4X4_50";
  std::string ids;
  double side_m = 0.0;
  std::string name;
  int origin = -1;
  std::string out;
  std::string json;
  bool force = false;
};

void RunCalibConstellation(const CalibConstellationArgs& args) {
  if (!(args.side_m > 0.0)) throw ConfigError("calib constellation: --side-m must be positive");
  if (args.name.empty()) throw ConfigError("calib constellation: --name is required");
  RefuseToOverwrite(args.out, args.force);
  RefuseToOverwrite(args.json, args.force);
  const std::vector<int> ids = ParseIdList(args.ids, args.dictionary, "calib constellation: --ids");
  std::map<int, double> sides;
  for (int id : ids) sides[id] = args.side_m;
  Recording recording = OpenRecording(args.input, FrameSourceOptions{}, args.calib);
  if (!recording.camera) throw ConfigError("calib constellation: '" + args.input + "' has no calibration: give --calib");
  const auto detector = CreateMarkerDetector("aruco", {{"dictionary", args.dictionary}});
  AdmissionOptions admission;
  admission.cells = MakeMarkerPattern(args.dictionary, 0).cells;
  std::optional<Camera> camera;
  std::vector<FrameMarkers> frames;
  RecordingFrame frame;
  while (recording.frames->Next(&frame)) {
    if (!camera) camera = recording.camera->ForImageSize(frame.image.width, frame.image.height, false);
    FrameMarkers markers{frame.index, frame.timestamp_ns, {}};
    for (const MarkerDetection& d : detector->Detect(frame.image))
      if (sides.count(d.id)) markers.markers.push_back(AdmitMarker(d, sides.at(d.id), *camera, frame.image, admission));
    frames.push_back(std::move(markers));
  }
  if (!camera) throw IoError("calib constellation: '" + args.input + "' has no frames");
  calib::ConstellationCalibrationOptions options;
  options.origin_marker = args.origin;
  const calib::ConstellationLayout layout = calib::CalibrateConstellation(*camera, frames, sides, options);

  nlohmann::json file = {{"schema", "monotag.constellation/1"}, {"name", args.name}, {"dictionary", args.dictionary},
                         {"markers", nlohmann::json::array()}};
  for (const auto& [id, body_from_marker] : layout.body_from_marker)
    file["markers"].push_back({{"id", id}, {"side_m", layout.side_m.at(id)}, {"body_from_marker", PoseToJson(body_from_marker)}});
  std::printf("%d frames, %d posed; body frame: marker %d\n%6s %8s %10s %10s\n", layout.frames, layout.frames_posed,
              layout.origin_marker, "marker", "views", "rms px", "max px");
  nlohmann::json residuals = nlohmann::json::array();
  for (const calib::MarkerResidual& r : layout.residuals) {
    std::printf("%6d %8d %10.3f %10.3f\n", r.id, r.views, r.rms_px, r.max_px);
    residuals.push_back({{"id", r.id}, {"views", r.views}, {"rms_px", r.rms_px}, {"max_px", r.max_px}});
  }
  if (!layout.never_seen.empty()) {
    std::string missing;
    for (int id : layout.never_seen) missing += (missing.empty() ? "" : ", ") + std::to_string(id);
    Log()->warn("calib constellation: markers {} were never admitted and are not in the layout", missing);
  }
  WriteFileAtomically(args.out, file.dump(2) + "\n");
  if (!args.json.empty()) {
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& [pair, views] : layout.pair_views) pairs.push_back({{"markers", {pair.first, pair.second}}, {"views", views}});
    const nlohmann::json report = {{"schema", "monotag.constellation_calibration/1"},
                                   {"name", args.name},
                                   {"frames", layout.frames},
                                   {"frames_posed", layout.frames_posed},
                                   {"origin_marker", layout.origin_marker},
                                   {"markers", residuals},
                                   {"pair_views", pairs},
                                   {"never_seen", layout.never_seen}};
    WriteFileAtomically(args.json, report.dump(2) + "\n");
  }
}

}  // namespace

void AddCalibCommand(CLI::App* app) {
  CLI::App* calib =
      app->add_subcommand("calib", "Calibration: camera intrinsics from board photos, constellation layouts");
  calib->require_subcommand(1);
  auto args = std::make_shared<CalibCameraArgs>();
  CLI::App* camera = calib->add_subcommand("camera", "Calibrate a camera from photos of a ChArUco board or chessboard");
  camera->add_option("images", args->images, "Image files or folders of images")->required();
  camera->add_option("--board", args->board.type, "Board type")->check(CLI::IsMember({"charuco", "chessboard"}));
  camera->add_option("--squares", args->squares, "Squares across x and y, e.g. 5x7");
  camera->add_option("--square-m", args->board.square_m, "Square side (m)");
  camera->add_option("--marker-m", args->board.marker_m, "ChArUco marker side (m)");
  camera->add_option("--dictionary", args->board.dictionary, "ChArUco marker dictionary");
  camera->add_option("--model", args->options.model, "Camera model")
      ->check(CLI::IsMember({"pinhole", "radtan", "fisheye"}));
  camera->add_flag("--fix-k3", args->options.fix_k3, "radtan with k1 k2 p1 p2 only");
  camera->add_option("--out", args->out, "Calibration to write (OpenCV YAML, readable by --calib)")->required();
  camera->add_option("--kalibr", args->kalibr, "Also write a Kalibr camchain YAML");
  camera->add_option("--json", args->json, "Report: RMS, per-view errors, coverage");
  camera->add_option("--coverage", args->coverage, "PNG of the image area covered by the corners used");
  camera->add_flag("--force", args->force, "Replace existing output files");
  camera->callback([args] { RunCalibCamera(*args); });

  auto fixture = std::make_shared<CalibConstellationArgs>();
  CLI::App* constellation =
      calib->add_subcommand("constellation", "A constellation's layout file from a recording of the fixture alone");
  constellation->add_option("input", fixture->input, "Recording, video or image folder of the fixture")->required();
  constellation->add_option("--calib", fixture->calib, "Camera calibration (default: the recording's)");
  constellation->add_option("--dictionary", fixture->dictionary, "Marker dictionary");
  constellation->add_option("--ids", fixture->ids, "The fixture's marker ids, e.g. 20-24")->required();
  constellation->add_option("--side-m", fixture->side_m, "Side of the fixture's black squares (m)")->required();
  constellation->add_option("--name", fixture->name, "The constellation's name")->required();
  constellation->add_option("--origin", fixture->origin, "Marker whose frame is the body frame (default: the best seen)");
  constellation->add_option("--out", fixture->out, "Layout file to write (schema monotag.constellation/1)")->required();
  constellation->add_option("--json", fixture->json, "Report: per-marker residuals, views per marker pair");
  constellation->add_flag("--force", fixture->force, "Replace existing output files");
  constellation->callback([fixture] { RunCalibConstellation(*fixture); });
}

}  // namespace monotag::cli
