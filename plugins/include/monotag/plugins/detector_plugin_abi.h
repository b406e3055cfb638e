/* MonoTag external marker-detector plugin ABI (C, stable).
 *
 * A plugin is a shared library exporting one symbol:
 *
 *   const monotag_detector_plugin* monotag_detector_plugin_entry(void);
 *
 * returning a pointer to a static table whose abi_version equals
 * MONOTAG_DETECTOR_PLUGIN_ABI_VERSION. MonoTag loads it with
 * `monotag detect|run --detector path/to/libX.so` and passes the detector's JSON
 * sub-config (the "plugin" section of the effective config) to create().
 *
 * Contract for detections: corners in ArUco order (top-left, top-right, bottom-right,
 * bottom-left as seen on the printed marker), pixel convention of OpenCV (centre of pixel
 * (0,0) at 0.0), x then y per corner. detect() is called with 8-bit gray images in frame
 * order from one thread; it must be deterministic.
 */
#ifndef MONOTAG_PLUGINS_DETECTOR_PLUGIN_ABI_H_
#define MONOTAG_PLUGINS_DETECTOR_PLUGIN_ABI_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MONOTAG_DETECTOR_PLUGIN_ABI_VERSION 1u
#define MONOTAG_DETECTOR_PLUGIN_ENTRY "monotag_detector_plugin_entry"

typedef struct monotag_detection {
  int32_t id;
  double corners_px[8]; /* x0 y0 x1 y1 x2 y2 x3 y3, canonical order */
  double decision_margin; /* negative when unknown */
} monotag_detection;

typedef struct monotag_detector_plugin {
  uint32_t abi_version;   /* MONOTAG_DETECTOR_PLUGIN_ABI_VERSION */
  const char* name;       /* short name, e.g. "example" */
  const char* dictionary; /* OpenCV dictionary name of the ids it reports */
  /* Returns a handle, or NULL with a message in error (size error_size). */
  void* (*create)(const char* config_json, char* error, size_t error_size);
  /* Writes up to `capacity` detections; returns how many were found (which may exceed
   * capacity: the caller then retries with a larger buffer), or -1 on failure. */
  int32_t (*detect)(void* handle, const uint8_t* gray, int32_t width, int32_t height, int32_t stride,
                    monotag_detection* out, int32_t capacity);
  void (*destroy)(void* handle);
} monotag_detector_plugin;

typedef const monotag_detector_plugin* (*monotag_detector_plugin_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* MONOTAG_PLUGINS_DETECTOR_PLUGIN_ABI_H_ */
