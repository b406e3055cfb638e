#pragma once
// The synthetic scene: what `monotag synth` renders. Everything is a textured rectangle
// (planes, box faces) or a marker (an exact black square with a white quiet zone), seen
// by a camera that follows waypoints. Units: metres, seconds, degrees only where named.

#include <cstdint>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"

namespace monotag::synth {

struct TextureSpec {
  // "blocks": shapes at several scales over value noise (corners for ORB);
  // "noise": value noise only; "flat": a nearly uniform, low-texture surface.
  std::string type = "blocks";
  uint32_t seed = 1;
  double texel_m = 0.002;
  double mean = 0.55;      // mean albedo in [0, 1]
  double contrast = 0.35;  // albedo spread
  std::vector<double> feature_scales_m = {0.12, 0.04, 0.012};
};

// A rectangle in the xy plane of its frame, centred at the origin, visible from +z.
struct SurfaceSpec {
  std::string name;
  Rigid3d world_from_surface;
  double width_m = 1.0;   // along x
  double height_m = 1.0;  // along y
  TextureSpec texture;
  // Light the surface gives off, added to the lit albedo (a window or a lamp shade); 0 for
  // an ordinary surface. Values near or above 1 saturate the image.
  double emission = 0.0;
};

struct BoxSpec {
  std::string name;
  Rigid3d world_from_box;  // box centre
  Eigen::Vector3d size_m = Eigen::Vector3d::Constant(0.1);
  TextureSpec texture;
};

// Marker frame as OpenCV's: origin at the centre, x right, y up, z out of the printed face.
// `side_m` is the side of the black square; corners in canonical order are
// (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2).
struct MarkerSpec {
  int id = 0;
  double side_m = 0.048;
  Rigid3d parent_from_marker;  // world for static markers, body for constellation markers
  // Covered by a blank white card until this time (the marker's whole square and border).
  double covered_until_s = 0.0;
};

struct BodyWaypoint {
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();  // roll about x, pitch y, yaw z
};

struct ConstellationSpec {
  std::string name;
  Eigen::Vector3d body_size_m = Eigen::Vector3d(0.06, 0.06, 0.04);  // body box, centred
  TextureSpec texture;
  std::vector<MarkerSpec> markers;  // body_from_marker
  std::vector<BodyWaypoint> path;   // world_from_body over time
};

struct CameraWaypoint {
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at_m = Eigen::Vector3d::UnitY();
};

// Head-like jitter: a few incommensurate sinusoids per axis, seeded.
struct JitterSpec {
  double rotation_deg = 0.4;
  double translation_m = 0.002;
  uint32_t seed = 7;
};

struct CameraSpec {
  std::string model = "pinhole";  // pinhole | radtan | fisheye
  int width = 640;
  int height = 480;
  double hfov_deg = 75.0;
  std::vector<double> distortion;  // model's OpenCV coefficients; empty = defaults
};

// A point light: a surface at distance d whose normal makes angle a with the light receives
// intensity * cos(a) / d^2 on top of the ambient light.
struct LightSpec {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double intensity = 1.0;  // irradiance at 1 m, facing the light, relative to `light`
};

struct RenderSpec {
  int supersampling = 4;  // per axis, on pixels that contain an edge
  double noise_sigma = 1.5;  // grey levels
  int motion_blur_samples = 1;  // 1 = none
  double exposure_s = 0.012;    // shutter time spread by motion blur
  double brightness_amplitude = 0.0;  // relative gain change, sinusoidal
  double brightness_period_s = 6.0;
  double marker_black = 0.05;
  double marker_white = 0.92;
  int quiet_zone_cells = 1;
  double light = 1.0;  // global gain
  // With no point lights every surface is lit evenly (gain `light`); with some, a surface
  // receives `ambient` plus each light's falloff, so brightness varies across the room.
  double ambient = 1.0;
  std::vector<LightSpec> lights;
};

struct Scene {
  std::string name;
  uint32_t seed = 1;
  double fps = 30.0;
  int frames = 300;
  std::string dictionary = "DICT_4X4_50";
  CameraSpec camera;
  std::vector<SurfaceSpec> surfaces;
  std::vector<BoxSpec> boxes;
  std::vector<MarkerSpec> markers;  // static anchors, world_from_marker
  std::vector<ConstellationSpec> constellations;
  std::vector<CameraWaypoint> camera_path;
  JitterSpec jitter;
  RenderSpec render;
};

Camera MakeCamera(const CameraSpec& spec);

// Canonical corners of a marker of side `side_m` in its own frame.
std::vector<Eigen::Vector3d> MarkerCornersInMarkerFrame(double side_m);

}  // namespace monotag::synth
