// Test fixture: a plugin that declares a future ABI version; the loader must refuse it.
#include "monotag/plugins/detector_plugin_abi.h"

namespace {
const monotag_detector_plugin kPlugin = {MONOTAG_DETECTOR_PLUGIN_ABI_VERSION + 1, "wrong_abi", "DICT_4X4_50",
                                         nullptr, nullptr, nullptr};
}  // namespace

extern "C" __attribute__((visibility("default"))) const monotag_detector_plugin* monotag_detector_plugin_entry(void) {
  return &kPlugin;
}
