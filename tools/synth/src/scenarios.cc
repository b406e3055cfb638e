#include "monotag/synth/scenarios.h"

#include <cmath>
#include <functional>
#include <map>

#include "monotag/core/angles.h"
#include "monotag/core/errors.h"
#include "monotag/synth/motion.h"

namespace monotag::synth {
namespace {


Eigen::Quaterniond Yaw(double deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * kDegToRad, Eigen::Vector3d::UnitZ()));
}

TextureSpec Texture(uint32_t seed, const std::string& type = "blocks", double mean = 0.55) {
  TextureSpec t;
  t.type = type;
  t.seed = seed;
  t.mean = mean;
  return t;
}

// A closed room: floor, ceiling and four walls, all facing inwards.
void AddRoom(Scene* scene, double x0, double x1, double y0, double y1, double height,
             const std::string& texture_type) {
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, w = x1 - x0, d = y1 - y0;
  auto surface = [&](const std::string& name, const Eigen::Matrix3d& axes,
                     const Eigen::Vector3d& centre, double sw, double sh, uint32_t seed, double mean) {
    SurfaceSpec s;
    s.name = name;
    s.world_from_surface = Rigid3d(Eigen::Quaterniond(axes), centre);
    s.width_m = sw;
    s.height_m = sh;
    s.texture = Texture(seed, texture_type, mean);
    s.texture.texel_m = 0.004;
    s.texture.feature_scales_m = {0.3, 0.1, 0.03};
    scene->surfaces.push_back(s);
  };
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(),
                        ez = Eigen::Vector3d::UnitZ();
  auto axes = [](const Eigen::Vector3d& u, const Eigen::Vector3d& v, const Eigen::Vector3d& n) {
    Eigen::Matrix3d m;
    m << u, v, n;
    return m;
  };
  surface("floor", axes(ex, ey, ez), {cx, cy, 0.0}, w, d, 101, 0.45);
  surface("ceiling", axes(ex, -ey, -ez), {cx, cy, height}, w, d, 102, 0.7);
  surface("wall_north", axes(-ex, -ez, -ey), {cx, y1, height / 2}, w, height, 103, 0.6);
  surface("wall_south", axes(ex, -ez, ey), {cx, y0, height / 2}, w, height, 104, 0.6);
  surface("wall_east", axes(ey, -ez, -ex), {x1, cy, height / 2}, d, height, 105, 0.55);
  surface("wall_west", axes(-ey, -ez, ex), {x0, cy, height / 2}, d, height, 106, 0.55);
}

// A desk top at `height` with a few objects on it (boxes: books, a monitor, a mug).
void AddDesk(Scene* scene, const std::string& name, const Eigen::Vector3d& centre, double yaw_deg,
             uint32_t seed, const std::string& texture_type) {
  const Eigen::Quaterniond yaw = Yaw(yaw_deg);
  SurfaceSpec top;
  top.name = name + "_top";
  top.world_from_surface = Rigid3d(yaw, centre);
  top.width_m = 1.4;
  top.height_m = 0.8;
  top.texture = Texture(seed, texture_type, 0.5);
  top.texture.texel_m = 0.0015;
  scene->surfaces.push_back(top);
  struct Item { Eigen::Vector3d offset, size; double yaw; };
  const Item items[] = {{{-0.45, 0.25, 0.0}, {0.22, 0.30, 0.05}, 10.0},
                        {{0.0, 0.33, 0.0}, {0.55, 0.06, 0.35}, 0.0},
                        {{0.48, 0.15, 0.0}, {0.08, 0.08, 0.10}, 0.0},
                        {{0.42, -0.22, 0.0}, {0.16, 0.12, 0.03}, -25.0}};
  uint32_t s = seed * 10;
  for (const Item& item : items) {
    BoxSpec box;
    box.name = name + "_item" + std::to_string(s % 10);
    Eigen::Vector3d offset = item.offset;
    offset.z() = item.size.z() / 2;
    box.world_from_box = Rigid3d(yaw * Yaw(item.yaw), centre + yaw * offset);
    box.size_m = item.size;
    box.texture = Texture(s++, texture_type, 0.5);
    box.texture.texel_m = 0.0015;
    box.texture.feature_scales_m = {0.05, 0.015, 0.005};
    scene->boxes.push_back(box);
  }
}

CameraWaypoint Waypoint(double t_s, const Eigen::Vector3d& position, const Eigen::Vector3d& look_at) {
  CameraWaypoint w;
  w.t_s = t_s;
  w.position_m = position;
  w.look_at_m = look_at;
  return w;
}

// A scene with the common camera and seeds and nothing in it yet.
Scene EmptyScene(const std::string& name, uint32_t seed) {
  Scene scene;
  scene.name = name;
  scene.seed = seed;
  scene.fps = 30.0;
  scene.camera.hfov_deg = 70.0;
  scene.jitter.seed = seed + 3;
  return scene;
}

void AddDeskMarker(Scene* scene, int id, const Eigen::Vector3d& position, double yaw_deg,
                   double side_m = 0.048) {
  MarkerSpec marker;
  marker.id = id;
  marker.side_m = side_m;
  marker.parent_from_marker = Rigid3d(Yaw(yaw_deg), position);
  scene->markers.push_back(marker);
}

// A loop over a desk: the camera circles in front of it while looking at the desk top.
std::vector<CameraWaypoint> DeskLoopPath(const Eigen::Vector3d& desk, double duration_s) {
  std::vector<CameraWaypoint> path;
  const int n = 9;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979 * i / (n - 1);
    CameraWaypoint w;
    w.t_s = duration_s * i / (n - 1);
    w.position_m = desk + Eigen::Vector3d(0.28 * std::sin(a), -0.42 + 0.12 * (1 - std::cos(a)),
                                          0.42 + 0.06 * std::sin(2 * a));
    w.look_at_m = desk + Eigen::Vector3d(0.08 * std::sin(a), 0.05, 0.0);
    path.push_back(w);
  }
  return path;
}

Scene BaseDeskScene(const std::string& name, uint32_t seed, const std::string& texture_type) {
  Scene scene = EmptyScene(name, seed);
  AddRoom(&scene, -2.5, 2.5, -2.5, 2.5, 2.7, texture_type);
  AddDesk(&scene, "desk", {0.0, 0.6, 0.75}, 0.0, 11, texture_type);
  return scene;
}

// One desk, two 48 mm markers on it, a 10 s loop back to the start.
Scene DeskWithTwoMarkers(const std::string& name, uint32_t seed, const std::string& texture_type) {
  Scene scene = BaseDeskScene(name, seed, texture_type);
  AddDeskMarker(&scene, 0, {-0.13, 0.52, 0.75}, 12.0);
  AddDeskMarker(&scene, 1, {0.16, 0.62, 0.75}, -20.0);
  scene.frames = 300;
  scene.camera_path = DeskLoopPath({0.0, 0.6, 0.75}, 10.0);
  return scene;
}

Scene DeskLoop(uint32_t seed) { return DeskWithTwoMarkers("desk_loop", seed, "blocks"); }

// desk_loop with both markers under blank cards for the first 4 s: the map starts and
// explores at arbitrary scale, the markers appear, and only then does anything give scale.
Scene LateMarkers(uint32_t seed) {
  Scene scene = DeskWithTwoMarkers("late_markers", seed, "blocks");
  for (MarkerSpec& m : scene.markers) m.covered_until_s = 4.0;
  return scene;
}
// desk_loop's scene (the same for the same seed) walked along another path: it starts to
// the right of the desk, where desk_loop never starts, sweeps to the left at other heights
// and comes back. What a second recording of the same workstation looks like (--atlas-in).
Scene DeskLoopRevisit(uint32_t seed) {
  Scene scene = DeskWithTwoMarkers("desk_loop_revisit", seed, "blocks");
  const Eigen::Vector3d desk(0.0, 0.6, 0.75);
  scene.camera_path = {
      Waypoint(0.0, desk + Eigen::Vector3d(0.36, -0.28, 0.38), desk + Eigen::Vector3d(0.06, 0.04, 0.0)),
      Waypoint(2.0, desk + Eigen::Vector3d(0.20, -0.48, 0.50), desk + Eigen::Vector3d(0.02, 0.06, 0.0)),
      Waypoint(4.0, desk + Eigen::Vector3d(-0.05, -0.52, 0.46), desk + Eigen::Vector3d(-0.04, 0.05, 0.0)),
      Waypoint(6.0, desk + Eigen::Vector3d(-0.32, -0.36, 0.40), desk + Eigen::Vector3d(-0.08, 0.04, 0.0)),
      Waypoint(8.0, desk + Eigen::Vector3d(-0.18, -0.30, 0.34), desk + Eigen::Vector3d(-0.02, 0.02, 0.0)),
      Waypoint(10.0, desk + Eigen::Vector3d(0.10, -0.40, 0.44), desk + Eigen::Vector3d(0.04, 0.05, 0.0)),
  };
  return scene;
}

Scene LowTexture(uint32_t seed) { return DeskWithTwoMarkers("low_texture", seed, "flat"); }

Scene NoMarkers(uint32_t seed) {
  Scene scene = BaseDeskScene("no_markers", seed, "blocks");
  scene.frames = 300;
  scene.camera_path = DeskLoopPath({0.0, 0.6, 0.75}, 10.0);
  return scene;
}

// two_stations' layout: desk A on the north wall (the camera looks north at it), desk B on
// the east wall (looked at eastwards), never seen together; the eyes in front of them.
const Eigen::Vector3d kDeskA(0.0, 2.0, 0.75), kDeskB(6.8, 0.0, 0.75);
const Eigen::Vector3d kEyeA = kDeskA + Eigen::Vector3d(0.0, -0.5, 0.45);
const Eigen::Vector3d kEyeB = kDeskB + Eigen::Vector3d(-0.5, 0.0, 0.45);

// The first 3.5 s at desk A (a look over it, rising towards the room), then `walk`.
std::vector<CameraWaypoint> FromStationA(const std::vector<CameraWaypoint>& walk) {
  const Eigen::Vector3d up(0, 0, 0.35);
  std::vector<CameraWaypoint> path = {
      Waypoint(0.0, kEyeA + Eigen::Vector3d(-0.1, 0, 0), kDeskA),
      Waypoint(2.0, kEyeA + Eigen::Vector3d(0.12, 0.05, 0.02), kDeskA + Eigen::Vector3d(0.05, 0, 0)),
      Waypoint(3.5, kEyeA + up * 0.5, kDeskA + Eigen::Vector3d(1.0, -0.3, 0.5))};
  path.insert(path.end(), walk.begin(), walk.end());
  return path;
}

// Two workstations never seen together, 7 m apart: A, the walk to B, B, back to A.
Scene TwoStations(uint32_t seed) {
  Scene scene = EmptyScene("two_stations", seed);
  AddRoom(&scene, -2.0, 7.5, -2.0, 2.6, 2.7, "blocks");
  const Eigen::Vector3d a = kDeskA, b = kDeskB;
  AddDesk(&scene, "desk_a", a, 0.0, 21, "blocks");
  AddDesk(&scene, "desk_b", b, -90.0, 31, "blocks");
  AddDeskMarker(&scene, 0, a + Eigen::Vector3d(-0.14, -0.08, 0.0), 8.0);
  AddDeskMarker(&scene, 1, a + Eigen::Vector3d(0.15, 0.02, 0.0), -15.0);
  AddDeskMarker(&scene, 2, b + Eigen::Vector3d(-0.08, 0.14, 0.0), 80.0);
  AddDeskMarker(&scene, 3, b + Eigen::Vector3d(0.02, -0.15, 0.0), 100.0);
  scene.camera_path = FromStationA({
      Waypoint(5.0, Eigen::Vector3d(1.5, 0.8, 1.55), Eigen::Vector3d(5.0, 0.3, 1.3)),
      Waypoint(7.5, Eigen::Vector3d(4.0, 0.3, 1.55), Eigen::Vector3d(7.5, 0.0, 1.0)),
      Waypoint(9.5, kEyeB, b),
      Waypoint(11.5, kEyeB + Eigen::Vector3d(0.03, 0.12, 0.02), b + Eigen::Vector3d(0, 0.05, 0)),
      // The head turns back through north (at most about 170 deg/s), so the look-at
      // target never passes close to the eye.
      Waypoint(12.2, kEyeB + Eigen::Vector3d(0.0, 0.0, 0.08), kEyeB + Eigen::Vector3d(1.4, 1.4, -0.2)),
      Waypoint(12.9, kEyeB + Eigen::Vector3d(-0.12, -0.12, 0.18), kEyeB + Eigen::Vector3d(-0.5, 2.0, 0.0)),
      Waypoint(13.6, kEyeB + Eigen::Vector3d(-0.3, -0.3, 0.3), Eigen::Vector3d(3.0, 0.5, 1.3)),
      Waypoint(15.5, Eigen::Vector3d(3.0, 0.8, 1.55), Eigen::Vector3d(0.0, 1.6, 1.1)),
      Waypoint(18.0, kEyeA + Eigen::Vector3d(0.1, 0, 0), a),
      Waypoint(20.0, kEyeA + Eigen::Vector3d(-0.08, 0.02, 0), a + Eigen::Vector3d(-0.03, 0, 0)),
  });
  scene.frames = 600;
  return scene;
}

// two_stations' room and stations, but the walk from A to B looks straight ahead at the far
// east wall, and the floor, the ceiling and the south and west walls are flat: forward
// motion towards a wall 3-7 m away has little parallax, the case where the visual scale
// drifts on the way (about 5 % by B) and re-anchoring at B must correct it. Ends at B.
Scene TwoStationsLowParallax(uint32_t seed) {
  Scene scene = TwoStations(seed);
  scene.name = "two_stations_low_parallax";
  for (SurfaceSpec& surface : scene.surfaces)
    if (surface.name == "floor" || surface.name == "ceiling" || surface.name == "wall_south" ||
        surface.name == "wall_west")
      surface.texture.type = "flat";
  scene.camera_path = FromStationA({
      Waypoint(5.5, Eigen::Vector3d(1.2, 1.1, 1.5), Eigen::Vector3d(7.5, 0.9, 1.4)),
      Waypoint(8.0, Eigen::Vector3d(4.4, 0.6, 1.5), Eigen::Vector3d(7.5, 0.5, 1.3)),
      Waypoint(10.0, kEyeB, kDeskB),
      Waypoint(12.0, kEyeB + Eigen::Vector3d(0.03, 0.12, 0.02), kDeskB + Eigen::Vector3d(0, 0.05, 0)),
      Waypoint(13.0, kEyeB + Eigen::Vector3d(-0.05, -0.08, 0.03), kDeskB + Eigen::Vector3d(0, -0.05, 0)),
  });
  scene.frames = 390;
  return scene;
}

// A walk around a room, looking outwards at the walls, back to where it started: the end
// sees the start again only after a full turn, a loop that tracking alone cannot close.
Scene RoomLoop(uint32_t seed) {
  Scene scene = EmptyScene("room_loop", seed);
  AddRoom(&scene, -2.5, 2.5, -2.5, 2.5, 2.7, "blocks");
  const Eigen::Vector3d desk(0.0, 1.9, 0.75);
  AddDesk(&scene, "desk", desk, 0.0, 41, "blocks");
  AddDeskMarker(&scene, 0, desk + Eigen::Vector3d(-0.14, -0.12, 0.0), 8.0, 0.08);
  AddDeskMarker(&scene, 1, desk + Eigen::Vector3d(0.16, -0.1, 0.0), -15.0, 0.08);
  const Eigen::Vector3d centre(0.0, 0.0, 1.45);
  const double pi = 3.14159265358979323846;
  for (int k = 0; k <= 12; ++k) {
    const double heading = 2.0 * pi * k / 12.0;  // from north, turning east
    const Eigen::Vector3d out(std::sin(heading), std::cos(heading), 0.0);
    scene.camera_path.push_back(
        Waypoint(1.0 * k, centre + 0.8 * out, centre + 2.5 * out - Eigen::Vector3d(0, 0, 0.45)));
  }
  scene.frames = 360;
  return scene;
}

ConstellationSpec MakeConstellation(const std::string& name, int first_id) {
  ConstellationSpec c;
  c.name = name;
  c.body_size_m = Eigen::Vector3d(0.06, 0.06, 0.04);
  c.texture = Texture(77, "noise", 0.35);
  c.texture.texel_m = 0.0005;
  const double side = 0.03;
  const double hx = c.body_size_m.x() / 2, hy = c.body_size_m.y() / 2, hz = c.body_size_m.z() / 2;
  // Marker frames: z = outward face normal, y = body up (+z) on the side faces.
  struct Face { Eigen::Vector3d x, y, z; double offset; };
  const Face faces[] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, hz},
                        {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}, hx},
                        {{0, -1, 0}, {0, 0, 1}, {-1, 0, 0}, hx},
                        {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}, hy},
                        {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}, hy}};
  int id = first_id;
  for (const Face& f : faces) {
    Eigen::Matrix3d axes;
    axes << f.x, f.y, f.z;
    MarkerSpec m;
    m.id = id++;
    m.side_m = side;
    m.parent_from_marker = Rigid3d(Eigen::Quaterniond(axes), f.z * f.offset);
    c.markers.push_back(m);
  }
  return c;
}

Scene WristStatic(uint32_t seed) {
  Scene scene = BaseDeskScene("wrist_static", seed, "blocks");
  AddDeskMarker(&scene, 0, {-0.25, 0.52, 0.75}, 12.0);
  AddDeskMarker(&scene, 1, {0.22, 0.64, 0.75}, -20.0);
  ConstellationSpec c = MakeConstellation("left", 10);
  BodyWaypoint rest;
  rest.position_m = Eigen::Vector3d(0.0, 0.55, 0.75 + c.body_size_m.z() / 2);
  rest.rpy_deg = Eigen::Vector3d(0, 0, 25);
  c.path = {rest};
  scene.constellations.push_back(c);
  scene.frames = 240;
  scene.camera_path = DeskLoopPath({0.0, 0.6, 0.75}, 8.0);
  return scene;
}

Scene WristDynamic(uint32_t seed) {
  Scene scene = BaseDeskScene("wrist_dynamic", seed, "blocks");
  AddDeskMarker(&scene, 0, {-0.25, 0.52, 0.75}, 12.0);
  AddDeskMarker(&scene, 1, {0.22, 0.64, 0.75}, -20.0);
  ConstellationSpec c = MakeConstellation("right", 20);
  const double duration = 8.0;
  for (int i = 0; i <= 8; ++i) {
    const double a = 2 * 3.14159265358979 * i / 8;
    BodyWaypoint w;
    w.t_s = duration * i / 8;
    w.position_m = Eigen::Vector3d(0.12 * std::sin(a), 0.45 + 0.05 * std::cos(a), 0.88 + 0.05 * std::sin(2 * a));
    w.rpy_deg = Eigen::Vector3d(20 * std::sin(a), 15 * std::cos(a), 40 * std::sin(a));
    c.path.push_back(w);
  }
  scene.constellations.push_back(c);
  scene.frames = 240;
  scene.camera_path = DeskLoopPath({0.0, 0.6, 0.75}, duration);
  return scene;
}

// A constellation calibration recording: the wrist fixture (wrist_dynamic's, markers
// 20-24) held 0.3 m in front of a camera on a tripod and turned once round its vertical
// axis while tilted back and forth, so that every side face is seen with its neighbours.
Scene WristFixture(uint32_t seed) {
  Scene scene = BaseDeskScene("wrist_fixture", seed, "blocks");
  ConstellationSpec c = MakeConstellation("right", 20);
  const Eigen::Vector3d held(0.0, 0.3, 1.05);
  const double duration = 8.0;
  for (int i = 0; i <= 16; ++i) {
    BodyWaypoint w;
    w.t_s = duration * i / 16;
    w.position_m = held + Eigen::Vector3d(0.02 * std::sin(0.7 * i), 0.0, 0.015 * std::cos(0.9 * i));
    // Yaw once round; roll and pitch tip the top face towards and away from the camera.
    w.rpy_deg = Eigen::Vector3d(35.0 * std::sin(i * 0.8), -35.0 + 25.0 * std::cos(i * 0.6), 360.0 * i / 16);
    c.path.push_back(w);
  }
  scene.constellations.push_back(c);
  scene.jitter.rotation_deg = 0.1;
  scene.jitter.translation_m = 0.0005;
  scene.camera_path = {Waypoint(0.0, held + Eigen::Vector3d(0.0, -0.3, 0.05), held)};
  scene.frames = 240;
  return scene;
}

// The camera recedes from and approaches a board of markers so that their projected
// size sweeps ~12-150 px: the corner-accuracy benchmark and the renderer's exactness tests.
Scene MarkerSizes(uint32_t seed) {
  Scene scene = EmptyScene("marker_sizes", seed);
  scene.jitter.rotation_deg = 0.2;
  AddRoom(&scene, -3, 3, -3, 3, 2.7, "blocks");
  AddDesk(&scene, "desk", {0.0, 0.6, 0.75}, 0.0, 11, "blocks");
  int id = 0;
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 3; ++col)
      AddDeskMarker(&scene, id++, {-0.2 + 0.2 * col, 0.45 + 0.16 * row, 0.75}, 15.0 * (col - 1) + 5 * row,
                    row == 0 ? 0.048 : 0.03);
  const Eigen::Vector3d target(0.0, 0.53, 0.75);
  scene.camera_path = {Waypoint(0.0, {0.05, 0.25, 1.0}, target), Waypoint(3.0, {-0.3, -0.6, 1.6}, target),
                       Waypoint(6.0, {0.2, -0.1, 1.05}, target), Waypoint(8.0, {0.35, 0.15, 0.95}, target)};
  scene.frames = 240;
  return scene;
}

// A close hand-held camera over a weakly textured table that carries a dense printed board
// of 18 unsurveyed 34 mm anchors (6 x 3, 7 cm apart), with strong barrel distortion (k1
// -0.42), head jitter and motion blur: what a user records when trying MonoTag on a board.
Scene MarkerBoard(uint32_t seed) {
  Scene scene = EmptyScene("marker_board", seed);
  AddRoom(&scene, -2.5, 2.5, -2.5, 2.5, 2.7, "flat");
  AddDesk(&scene, "desk", {0.0, 0.6, 0.75}, 0.0, 11, "blocks");
  int id = 0;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 6; ++col)
      AddDeskMarker(&scene, id++, {-0.192 + 0.07 * col, 0.513 + 0.07 * row, 0.75}, 0.0, 0.034);
  scene.camera.model = "radtan";
  scene.camera.hfov_deg = 80.0;
  scene.camera.distortion = {-0.42, 0.2, 0.0005, -0.0003, -0.05};
  scene.jitter.rotation_deg = 0.8;
  scene.jitter.translation_m = 0.003;
  scene.render.motion_blur_samples = 3;
  const Eigen::Vector3d board(0.0, 0.6, 0.75);
  // Held almost still over the board's near end (under 2 cm of travel) while the view pans
  // along it, so the first anchor soon leaves the view; then a slow move back over it.
  scene.camera_path = {Waypoint(0.0, {-0.02, 0.36, 1.05}, board + Eigen::Vector3d(-0.17, 0.0, 0.0)),
                       Waypoint(1.5, {-0.01, 0.365, 1.055}, board + Eigen::Vector3d(0.02, 0.02, 0.0)),
                       Waypoint(3.0, {0.0, 0.37, 1.05}, board + Eigen::Vector3d(0.17, 0.0, 0.0)),
                       Waypoint(5.0, {0.10, 0.45, 1.08}, board + Eigen::Vector3d(0.0, 0.0, 0.0))};
  scene.frames = 150;
  return scene;
}

// A poster, a picture or a door leaf: a textured rectangle hung 5 mm in front of a wall
// whose inward normal is `normal` (horizontal), centred at `centre`.
void AddWallItem(Scene* scene, const std::string& name, const Eigen::Vector3d& centre,
                 const Eigen::Vector3d& normal, double width, double height, TextureSpec texture) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d u = Eigen::Vector3d::UnitZ().cross(n).normalized();  // along the wall
  Eigen::Matrix3d axes;
  axes << -u, -Eigen::Vector3d::UnitZ(), n;  // x along the wall, y down, z into the room
  SurfaceSpec s;
  s.name = name;
  s.world_from_surface = Rigid3d(Eigen::Quaterniond(axes), centre + 0.005 * n);
  s.width_m = width;
  s.height_m = height;
  s.texture = std::move(texture);
  scene->surfaces.push_back(s);
}

// Camera waypoint at `eye` looking along compass heading `heading_deg` (0 = north, 90 =
// east) and `pitch_deg` below the horizon, at a target 2 m away.
CameraWaypoint Heading(double t_s, const Eigen::Vector3d& eye, double heading_deg, double pitch_deg) {
  const double h = heading_deg * kDegToRad, p = pitch_deg * kDegToRad;
  const Eigen::Vector3d direction(std::sin(h) * std::cos(p), std::cos(h) * std::cos(p), -std::sin(p));
  return Waypoint(t_s, eye, eye + 2.0 * direction);
}

// A furnished 6 x 4.5 m room as people record in: plain painted walls, a bright window and
// a desk lamp with strong light falloff, posters, a bookshelf, two desks with clutter, two
// small 48 mm anchors on desk A only (about 15-30 px wide from the chair, IPPE-ambiguous
// from across the room). 20 s at 848 x 480: work at desk A, a glance across the plain walls
// at up to about 200 deg/s, a walk at up to about 1.5 m/s to desk B, work there, a glance
// at the window, the walk back, work at A again. Motion blur and sensor noise.
Scene RoomWalk(uint32_t seed) {
  Scene scene = EmptyScene("room_walk", seed);
  scene.camera.width = 848;
  scene.camera.height = 480;
  scene.camera.hfov_deg = 75.0;
  AddRoom(&scene, -3.0, 3.0, -2.25, 2.25, 2.7, "flat");
  for (SurfaceSpec& s : scene.surfaces) {
    if (s.name == "floor") {  // worn wooden boards: low contrast, few sharp corners
      s.texture = Texture(107, "blocks", 0.4);
      s.texture.contrast = 0.12;
      s.texture.texel_m = 0.004;
      s.texture.feature_scales_m = {0.5, 0.15, 0.05};
    } else if (s.name != "ceiling") {
      s.texture.mean = 0.78;  // off-white paint
    }
  }
  const Eigen::Vector3d desk_a(-1.5, 1.85, 0.75), desk_b(2.6, -0.7, 0.75);
  AddDesk(&scene, "desk_a", desk_a, 0.0, 51, "blocks");
  AddDesk(&scene, "desk_b", desk_b, -90.0, 61, "blocks");
  AddDeskMarker(&scene, 0, desk_a + Eigen::Vector3d(-0.17, -0.16, 0.0), 10.0);
  AddDeskMarker(&scene, 1, desk_a + Eigen::Vector3d(0.2, -0.22, 0.0), -18.0);

  // Wall furniture: posters above the desks and by the door, a bookshelf on the south wall.
  auto poster = [](uint32_t seed_value, double mean) {
    TextureSpec t = Texture(seed_value, "blocks", mean);
    t.texel_m = 0.002;
    t.feature_scales_m = {0.12, 0.04, 0.012};
    return t;
  };
  const Eigen::Vector3d north(0, -1, 0), south(0, 1, 0), east(-1, 0, 0), west(1, 0, 0);
  AddWallItem(&scene, "poster_a", {-1.45, 2.25, 1.75}, north, 0.6, 0.8, poster(201, 0.5));
  AddWallItem(&scene, "poster_b", {2.99, -0.6, 1.7}, east, 0.7, 0.5, poster(202, 0.45));
  AddWallItem(&scene, "poster_door", {-1.8, -2.25, 1.55}, south, 0.45, 0.6, poster(203, 0.55));
  TextureSpec door = Texture(204, "flat", 0.62);
  AddWallItem(&scene, "door", {-1.8, -2.25, 1.0}, south, 0.9, 2.0, door);
  BoxSpec shelf;
  shelf.name = "bookshelf";
  shelf.world_from_box = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.6, -2.07, 0.9));
  shelf.size_m = Eigen::Vector3d(1.1, 0.35, 1.8);
  shelf.texture = Texture(205, "blocks", 0.45);
  shelf.texture.texel_m = 0.002;
  shelf.texture.feature_scales_m = {0.2, 0.05, 0.015};
  scene.boxes.push_back(shelf);
  // What plain walls still carry: a rug, a radiator under the window, a clock, switches.
  SurfaceSpec rug;
  rug.name = "rug";
  rug.world_from_surface = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.4, 0.0, 0.003));
  rug.width_m = 2.0;
  rug.height_m = 1.4;
  rug.texture = Texture(207, "blocks", 0.5);
  rug.texture.texel_m = 0.003;
  rug.texture.feature_scales_m = {0.25, 0.08, 0.025};
  scene.surfaces.push_back(rug);
  auto small_box = [&](const std::string& name, const Eigen::Vector3d& centre, const Eigen::Vector3d& size,
                       uint32_t seed_value, double mean) {
    BoxSpec box;
    box.name = name;
    box.world_from_box = Rigid3d(Eigen::Quaterniond::Identity(), centre);
    box.size_m = size;
    box.texture = Texture(seed_value, "noise", mean);
    box.texture.texel_m = 0.002;
    scene.boxes.push_back(box);
  };
  small_box("radiator", {-2.94, -0.4, 0.45}, {0.1, 1.1, 0.55}, 208, 0.85);
  small_box("clock", {2.98, 1.2, 2.0}, {0.04, 0.3, 0.3}, 209, 0.25);
  small_box("switch_door", {-1.15, -2.24, 1.1}, {0.08, 0.02, 0.08}, 210, 0.9);
  small_box("switch_desk", {0.2, 2.24, 1.1}, {0.08, 0.02, 0.08}, 211, 0.9);
  small_box("socket_east", {2.99, 0.6, 0.3}, {0.02, 0.08, 0.08}, 212, 0.9);

  // A bright window on the west wall and the daylight it lets in; a lamp over desk A.
  SurfaceSpec window;
  window.name = "window";
  Eigen::Matrix3d window_axes;
  window_axes << Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0);
  window.world_from_surface = Rigid3d(Eigen::Quaterniond(window_axes), Eigen::Vector3d(-2.995, -0.4, 1.6));
  window.width_m = 1.3;
  window.height_m = 1.2;
  window.texture = Texture(206, "noise", 0.8);
  window.emission = 1.2;
  scene.surfaces.push_back(window);
  scene.render.ambient = 0.35;
  scene.render.lights = {{Eigen::Vector3d(-2.3, -0.4, 1.6), 1.4}, {Eigen::Vector3d(-2.2, 2.0, 1.45), 0.55}};
  scene.render.noise_sigma = 2.5;
  scene.render.motion_blur_samples = 5;  // smooth streaks at 200 deg/s, not ghosts
  scene.render.exposure_s = 0.01;
  scene.jitter.rotation_deg = 0.6;
  scene.jitter.translation_m = 0.003;

  const Eigen::Vector3d eye_a = desk_a + Eigen::Vector3d(0.0, -0.95, 0.55);
  const Eigen::Vector3d eye_b = desk_b + Eigen::Vector3d(-0.8, 0.0, 0.85);  // standing
  const Eigen::Vector3d at_a = desk_a + Eigen::Vector3d(0.0, 0.05, 0.0), at_b = desk_b;
  scene.camera_path = {
      Waypoint(0.0, eye_a, at_a),
      Waypoint(1.3, eye_a + Eigen::Vector3d(0.08, 0.03, 0.0), at_a + Eigen::Vector3d(0.2, 0.0, 0.0)),
      Waypoint(2.6, eye_a + Eigen::Vector3d(-0.05, 0.0, 0.02), at_a + Eigen::Vector3d(-0.2, -0.05, 0.0)),
      // A glance east across the room (the plain wall, the clock, desk B far away) and back.
      Heading(3.1, eye_a + Eigen::Vector3d(0.02, 0.0, 0.01), 40.0, 15.0),
      Heading(3.45, eye_a + Eigen::Vector3d(0.04, -0.02, 0.02), 90.0, 8.0),
      Heading(4.3, eye_a + Eigen::Vector3d(0.03, -0.01, 0.02), 60.0, 12.0),
      Waypoint(4.9, eye_a, at_a),
      Waypoint(6.4, eye_a + Eigen::Vector3d(0.05, 0.02, 0.0), at_a + Eigen::Vector3d(0.15, 0.05, 0.0)),
      // Up and across the room to desk B, turning while walking.
      Heading(7.3, eye_a + Eigen::Vector3d(0.1, -0.1, 0.3), 55.0, 20.0),
      Heading(8.4, Eigen::Vector3d(-0.5, 0.55, 1.62), 105.0, 12.0),
      Heading(9.6, Eigen::Vector3d(0.9, -0.3, 1.6), 100.0, 20.0),
      Waypoint(10.7, eye_b, at_b),
      Waypoint(11.6, eye_b + Eigen::Vector3d(0.04, 0.1, 0.0), at_b + Eigen::Vector3d(0.0, 0.2, 0.0)),
      Waypoint(12.2, eye_b + Eigen::Vector3d(0.0, -0.05, 0.02), at_b + Eigen::Vector3d(0.0, -0.25, 0.0)),
      // A glance left at the window across the room, back to the desk, then the walk to A.
      Heading(12.95, eye_b, 25.0, 10.0),
      Heading(13.55, eye_b + Eigen::Vector3d(-0.02, 0.02, 0.0), -35.0, 5.0),
      Heading(14.25, eye_b + Eigen::Vector3d(-0.02, 0.0, 0.0), 40.0, 20.0),
      Waypoint(14.9, eye_b, at_b),
      Heading(15.75, eye_b + Eigen::Vector3d(-0.15, 0.05, 0.0), 10.0, 15.0),
      Heading(16.85, Eigen::Vector3d(0.6, 0.1, 1.6), -55.0, 15.0),
      Heading(18.0, Eigen::Vector3d(-0.9, 0.75, 1.55), -30.0, 30.0),
      Waypoint(18.8, eye_a + Eigen::Vector3d(0.05, 0.0, 0.05), at_a),
      Waypoint(19.5, eye_a + Eigen::Vector3d(-0.06, 0.03, 0.0), at_a + Eigen::Vector3d(-0.15, 0.0, 0.0)),
      Waypoint(20.0, eye_a + Eigen::Vector3d(0.04, 0.0, 0.0), at_a + Eigen::Vector3d(0.1, 0.05, 0.0)),
  };
  scene.frames = 600;
  return scene;
}

// room_walk with a second workstation marked the way the first is: desk A's two anchors
// repeated on desk B (ids 2 and 3, the same places on a desk turned by -90 deg). From the
// standing eye at B they are about 15-25 px wide and IPPE-ambiguous in every view, so B's
// scale is measured from their ranges (the interval closure) after the marker-free walk.
Scene RoomWalkTwoDesks(uint32_t seed) {
  Scene scene = RoomWalk(seed);
  scene.name = "room_walk_two_desks";
  const Eigen::Vector3d desk_b(2.6, -0.7, 0.75);
  AddDeskMarker(&scene, 2, desk_b + Eigen::Vector3d(-0.16, 0.17, 0.0), 10.0 - 90.0);
  AddDeskMarker(&scene, 3, desk_b + Eigen::Vector3d(-0.22, -0.2, 0.0), -18.0 - 90.0);
  return scene;
}

const std::map<std::string, std::function<Scene(uint32_t)>>& Registry() {
  static const std::map<std::string, std::function<Scene(uint32_t)>> registry = {
      {"desk_loop", DeskLoop},         {"two_stations", TwoStations},
      {"desk_loop_revisit", DeskLoopRevisit},
      {"wrist_static", WristStatic},   {"wrist_dynamic", WristDynamic},
      {"low_texture", LowTexture},     {"no_markers", NoMarkers},
      {"marker_sizes", MarkerSizes},   {"room_loop", RoomLoop},
      {"marker_board", MarkerBoard},   {"late_markers", LateMarkers},
      {"room_walk", RoomWalk},         {"wrist_fixture", WristFixture},
      {"two_stations_low_parallax", TwoStationsLowParallax},
      {"room_walk_two_desks", RoomWalkTwoDesks},
  };
  return registry;
}

}  // namespace

std::vector<std::string> ScenarioNames() {
  std::vector<std::string> names;
  for (const auto& entry : Registry()) names.push_back(entry.first);
  return names;
}

Scene MakeScenario(const std::string& name, uint32_t seed) {
  const auto it = Registry().find(name);
  if (it == Registry().end()) {
    std::string known;
    for (const auto& n : ScenarioNames()) known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown scenario '" + name + "' (known: " + known + ")");
  }
  return it->second(seed);
}

}  // namespace monotag::synth
