// Loads an external detector plugin through the C entry point of detector_plugin_abi.h.
#include <dlfcn.h>

#include <filesystem>

#include "builtin_detectors.h"
#include "monotag/core/errors.h"
#include "monotag/plugins/detector_plugin_abi.h"

namespace monotag {
namespace {

class ExternalDetector : public MarkerDetector {
 public:
  ExternalDetector(const std::string& path, const nlohmann::json& config) : path_(path), config_(config) {
    if (!std::filesystem::is_regular_file(path))
      throw ConfigError("detector plugin '" + path + "' does not exist");
    library_ = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!library_) throw ConfigError("cannot load detector plugin '" + path + "': " + ::dlerror());
    void* symbol = ::dlsym(library_, MONOTAG_DETECTOR_PLUGIN_ENTRY);
    if (!symbol) {
      Close();
      throw ConfigError("detector plugin '" + path + "' has no entry point '" MONOTAG_DETECTOR_PLUGIN_ENTRY "'");
    }
    plugin_ = reinterpret_cast<monotag_detector_plugin_entry_fn>(symbol)();
    if (!plugin_ || plugin_->abi_version != MONOTAG_DETECTOR_PLUGIN_ABI_VERSION) {
      const unsigned found = plugin_ ? plugin_->abi_version : 0u;
      Close();
      throw ConfigError("detector plugin '" + path + "' has ABI version " + std::to_string(found) +
                        ", this MonoTag needs " + std::to_string(MONOTAG_DETECTOR_PLUGIN_ABI_VERSION));
    }
    if (!plugin_->create || !plugin_->detect || !plugin_->destroy || !plugin_->name || !plugin_->dictionary) {
      Close();
      throw ConfigError("detector plugin '" + path + "' has an incomplete function table");
    }
    char error[512] = {0};
    handle_ = plugin_->create(config_.dump().c_str(), error, sizeof(error));
    if (!handle_) {
      Close();
      throw ConfigError("detector plugin '" + path + "' refused its config: " + std::string(error));
    }
  }
  ~ExternalDetector() override {
    if (handle_) plugin_->destroy(handle_);
    Close();
  }
  ExternalDetector(const ExternalDetector&) = delete;
  ExternalDetector& operator=(const ExternalDetector&) = delete;

  std::vector<MarkerDetection> Detect(const Image& gray) override {
    MONOTAG_CHECK(gray.channels == 1, "detector plugins need a gray image");
    std::vector<monotag_detection> buffer(64);
    int32_t count = 0;
    for (int attempt = 0; attempt < 2; ++attempt) {
      count = plugin_->detect(handle_, gray.pixels.data(), gray.width, gray.height, gray.width, buffer.data(),
                              static_cast<int32_t>(buffer.size()));
      if (count < 0) throw RunError("detector plugin '" + path_ + "' failed on a frame");
      if (count <= static_cast<int32_t>(buffer.size())) break;
      buffer.resize(count);
    }
    std::vector<MarkerDetection> detections;
    for (int32_t i = 0; i < std::min<int32_t>(count, static_cast<int32_t>(buffer.size())); ++i) {
      MarkerDetection d;
      d.id = buffer[i].id;
      d.decision_margin = buffer[i].decision_margin;
      for (int k = 0; k < 4; ++k) d.corners_px[k] = Eigen::Vector2d(buffer[i].corners_px[2 * k], buffer[i].corners_px[2 * k + 1]);
      detections.push_back(d);
    }
    SortDetections(&detections);
    return detections;
  }

  std::string name() const override { return plugin_->name; }
  std::string dictionary() const override { return plugin_->dictionary; }
  nlohmann::json config() const override { return config_; }

 private:
  void Close() {
    if (library_) ::dlclose(library_);
    library_ = nullptr;
  }

  std::string path_;
  nlohmann::json config_;
  void* library_ = nullptr;
  const monotag_detector_plugin* plugin_ = nullptr;
  void* handle_ = nullptr;
};

}  // namespace

std::unique_ptr<MarkerDetector> LoadExternalDetector(const std::string& path, const nlohmann::json& config) {
  return std::make_unique<ExternalDetector>(path, config.is_null() ? nlohmann::json::object() : config);
}

}  // namespace monotag
