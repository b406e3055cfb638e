// The `apriltag` plugin: libapriltag 3.3. AprilTag's headers (and their `common/` folder
// and min/max macros) stay inside this file.
extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}
#undef min
#undef max

#include <algorithm>
#include <functional>

#include "builtin_detectors.h"
#include "monotag/core/option_list.h"
#include "monotag/frontend/corner_refinement.h"

namespace monotag {
namespace {

struct FamilyEntry {
  const char* apriltag_name;
  const char* opencv_name;  // the dictionary name MonoTag reports; AprilTag's own if OpenCV has none
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const FamilyEntry kFamilies[] = {
    {"tag36h11", "DICT_APRILTAG_36h11", tag36h11_create, tag36h11_destroy},
    {"tag36h10", "DICT_APRILTAG_36h10", tag36h10_create, tag36h10_destroy},
    {"tag25h9", "DICT_APRILTAG_25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", "DICT_APRILTAG_16h5", tag16h5_create, tag16h5_destroy},
    {"tagStandard41h12", "tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", "tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
    {"tagCircle21h7", "tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
};

const FamilyEntry& FindFamily(const std::string& name) {
  for (const FamilyEntry& f : kFamilies) {
    if (name == f.apriltag_name || name == f.opencv_name) return f;
  }
  std::string known;
  for (const FamilyEntry& f : kFamilies) known += (known.empty() ? "" : ", ") + std::string(f.apriltag_name);
  throw ConfigError("apriltag.family: unknown family '" + name + "' (known: " + known +
                    ", or the OpenCV names DICT_APRILTAG_*)");
}

struct AprilTagOptions {
  std::string family = "tag36h11";
  double quad_decimate = 1.0;  // full resolution: decimation costs corner accuracy
  double quad_sigma = 0.0;
  int threads = 1;
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int max_hamming = 1;          // bits corrected; AprilTag's own default of 2 admits more false ids
  double min_decision_margin = 0.0;
  bool edge_fit = true;         // MonoTag's edge-line corner refinement after AprilTag's

  nlohmann::json ToJson() const { return OptionsToJson(*this); }

  static AprilTagOptions FromJson(const nlohmann::json& json) {
    AprilTagOptions o;
    ReadOptions(json, "apriltag", &o);
    std::string error;
    if (!OptionsAreValid(o, "apriltag", &error)) throw ConfigError(error);
    FindFamily(o.family);
    return o;
  }
};

// Config section `apriltag`.
template <typename V>
void DeclareFields(V& v, AprilTagOptions& o) {
  v.Field("family", o.family, AnyValue(), "",
          "tag family (tag36h11, ...) or OpenCV name (set from markers.json unless given)");
  v.Field("quad_decimate", o.quad_decimate, AtLeast(1), "",
          "image decimation for the quad search (costs corner accuracy)");
  v.Field("quad_sigma", o.quad_sigma, AtLeast(0), "px", "Gaussian blur before the quad search");
  v.Field("threads", o.threads, Between(1, 64), "threads", "libapriltag's own worker threads");
  v.Field("refine_edges", o.refine_edges, AnyValue(), "", "libapriltag's edge refinement");
  v.Field("decode_sharpening", o.decode_sharpening, AtLeast(0), "", "sharpening of the decoded image");
  v.Field("max_hamming", o.max_hamming, Between(0, 3), "bits",
          "bit errors corrected (AprilTag's 2 admits more false ids)");
  v.Field("min_decision_margin", o.min_decision_margin, AtLeast(0), "",
          "detections with a lower decision margin are dropped");
  v.Field("edge_fit", o.edge_fit, AnyValue(), "", "MonoTag's edge-line corner refinement after AprilTag's");
}

// AprilTag's p[] wraps counter-clockwise starting at the tag's (-1, 1) corner; canonical
// corner k is AprilTag corner kAprilTagCorner[k] (established on renders of OpenCV's
// DICT_APRILTAG_36h11 patterns, tests/plugins/corner_contract_test.cc).
constexpr int kAprilTagCorner[4] = {1, 0, 3, 2};
// AprilTag puts the centre of pixel (0,0) at (0.5, 0.5).
constexpr double kAprilTagPixelOffset = -0.5;

class AprilTagDetector : public MarkerDetector {
 public:
  explicit AprilTagDetector(const AprilTagOptions& options)
      : options_(options), entry_(FindFamily(options.family)), family_(entry_.create()), detector_(apriltag_detector_create()) {
    apriltag_detector_add_family_bits(detector_, family_, options.max_hamming);
    detector_->quad_decimate = static_cast<float>(options.quad_decimate);
    detector_->quad_sigma = static_cast<float>(options.quad_sigma);
    detector_->nthreads = options.threads;
    detector_->refine_edges = options.refine_edges;
    detector_->decode_sharpening = options.decode_sharpening;
  }
  ~AprilTagDetector() override {
    apriltag_detector_destroy(detector_);
    entry_.destroy(family_);
  }
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  std::vector<MarkerDetection> Detect(const Image& gray) override {
    MONOTAG_CHECK(gray.channels == 1, "apriltag plugin needs a gray image");
    image_u8_t image = {gray.width, gray.height, gray.width, const_cast<uint8_t*>(gray.pixels.data())};
    zarray_t* found = apriltag_detector_detect(detector_, &image);
    std::vector<MarkerDetection> detections;
    for (int i = 0; i < zarray_size(found); ++i) {
      apriltag_detection_t* det = nullptr;
      zarray_get(found, i, &det);
      if (det->decision_margin < options_.min_decision_margin) continue;
      MarkerDetection d;
      d.id = det->id;
      d.hamming = det->hamming;
      d.decision_margin = det->decision_margin;
      for (int k = 0; k < 4; ++k) {
        const double* p = det->p[kAprilTagCorner[k]];
        d.corners_px[k] = Eigen::Vector2d(p[0] + kAprilTagPixelOffset, p[1] + kAprilTagPixelOffset);
      }
      if (options_.edge_fit) {
        EdgeFitOptions fit;
        fit.cells = family_->width_at_border;
        RefineCornersByEdgeFit(gray, &d.corners_px, fit);
      }
      detections.push_back(d);
    }
    apriltag_detections_destroy(found);
    SortDetections(&detections);
    return detections;
  }

  std::string name() const override { return "apriltag"; }
  std::string dictionary() const override { return entry_.opencv_name; }
  nlohmann::json config() const override { return options_.ToJson(); }

 private:
  AprilTagOptions options_;
  const FamilyEntry& entry_;
  apriltag_family_t* family_;
  apriltag_detector_t* detector_;
};

}  // namespace

std::vector<OptionInfo> AprilTagOptionList() { return ListOptions(AprilTagOptions(), "apriltag"); }

std::unique_ptr<MarkerDetector> CreateAprilTagDetector(const nlohmann::json& config) {
  return std::make_unique<AprilTagDetector>(
      AprilTagOptions::FromJson(config.is_null() ? nlohmann::json::object() : config));
}

}  // namespace monotag
