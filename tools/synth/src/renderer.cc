#include "monotag/synth/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "monotag/core/errors.h"
#include "monotag/frontend/marker_dictionary.h"
#include "monotag/synth/motion.h"
#include "texture.h"

namespace monotag::synth {
namespace {

constexpr int kTile = 16;
constexpr double kMarkerPriorityM = 2e-4;  // a marker printed on a surface wins over it
constexpr int64_t kNoHit = -1;

// A rectangle of the scene, fixed to the world (parent -1) or to a constellation body.
struct Primitive {
  Rigid3d parent_from_rect;
  int parent = -1;
  double half_u = 0.5;
  double half_v = 0.5;
  bool two_sided = true;
  int texture = -1;  // index into textures, or -1 for a marker
  int marker = -1;   // index into markers
  float emission = 0.0f;
};

struct MarkerInfo {
  int id = 0;
  double side_m = 0.0;
  double cell_m = 0.0;
  int quiet = 1;
  int grid = 0;  // cells across including the quiet zone
  int constellation = -1;
  Rigid3d parent_from_marker;
  MarkerPattern pattern;
  double covered_until_s = 0.0;
};

// A primitive placed in the camera frame for one frame.
struct CameraRect {
  Eigen::Vector3d centre, axis_u, axis_v, normal;
  double half_u, half_v, centre_dot_normal, radius;
  int primitive;
  bool covered = false;  // a marker under its blank card at this frame's time
};

struct Hit {
  int64_t label = kNoHit;  // primitive * 65536 + marker cell; equal labels = same shading region
  float albedo = 0.0f;
  int primitive = -1;
  double depth = 0.0;
};

struct FrameGeometry {
  std::vector<CameraRect> rects;
  std::vector<Eigen::Vector3d> lights;  // point light positions in the camera frame
  std::vector<std::vector<int>> tile_candidates;  // per tile, indices into rects
};

}  // namespace

class Renderer::Impl {
 public:
  Impl(const Scene& scene, int num_threads)
      : scene_(scene),
        camera_(MakeCamera(scene.camera)),
        camera_motion_(scene.camera_path, scene.jitter),
        num_threads_(std::max(1, num_threads)) {
    for (const ConstellationSpec& c : scene.constellations) body_motion_.emplace_back(c.path);
    BuildPrimitives();
    BuildRayTable();
  }

  const Camera& camera() const { return camera_; }
  int num_frames() const { return scene_.frames; }

  double FrameTime(int frame) const { return frame / scene_.fps; }

  FrameTruth Truth(int frame) const {
    FrameTruth truth;
    truth.index = frame;
    truth.timestamp_ns = SecondsToNs(FrameTime(frame));
    truth.world_from_camera = camera_motion_.WorldFromCamera(FrameTime(frame));
    for (const BodyMotion& body : body_motion_)
      truth.world_from_body.push_back(body.WorldFromBody(FrameTime(frame)));
    return truth;
  }

  std::vector<MarkerTruth> Markers(int frame) const {
    const FrameTruth truth = Truth(frame);
    std::vector<MarkerTruth> result;
    for (const MarkerInfo& marker : markers_) {
      MarkerTruth m;
      m.id = marker.id;
      m.side_m = marker.side_m;
      m.constellation = marker.constellation;
      const Rigid3d world_from_parent = marker.constellation < 0
                                            ? Rigid3d()
                                            : truth.world_from_body[marker.constellation];
      m.world_from_marker = world_from_parent * marker.parent_from_marker;
      for (const Eigen::Vector3d& corner : MarkerCornersInMarkerFrame(marker.side_m))
        m.corners_world_m.push_back(m.world_from_marker * corner);
      result.push_back(m);
    }
    return result;
  }

  Image Render(int frame) const {
    const int width = camera_.width(), height = camera_.height();
    std::vector<float> accumulated(static_cast<size_t>(width) * height, 0.0f);
    const int blur_samples = std::max(1, scene_.render.motion_blur_samples);
    for (int s = 0; s < blur_samples; ++s) {
      const double offset =
          blur_samples == 1 ? 0.0 : (s / (blur_samples - 1.0) - 0.5) * scene_.render.exposure_s;
      const FrameGeometry geometry = PlaceGeometry(FrameTime(frame) + offset);
      RenderAlbedo(geometry, &accumulated);
    }
    const double t = FrameTime(frame);
    const double gain =
        255.0 * scene_.render.light *
        (1.0 + scene_.render.brightness_amplitude *
                   std::sin(2.0 * 3.14159265358979 * t / scene_.render.brightness_period_s)) /
        blur_samples;
    // Noise is drawn sequentially from a per-frame seed: the same bytes for any thread count.
    std::mt19937 rng(scene_.seed * 2654435761u + static_cast<uint32_t>(frame) * 40503u + 1u);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(scene_.render.noise_sigma));
    const bool noisy = scene_.render.noise_sigma > 0.0;
    Image image(width, height, 1);
    for (size_t i = 0; i < accumulated.size(); ++i) {
      float value = static_cast<float>(accumulated[i] * gain);
      if (noisy) value += noise(rng);
      image.pixels[i] = static_cast<uint8_t>(std::clamp(std::lround(value), 0l, 255l));
    }
    return image;
  }

  ProbeHit Probe(int frame, const Eigen::Vector2d& pixel) const {
    ProbeHit result;
    const auto ray = camera_.Unproject(pixel);
    if (!ray) return result;
    const FrameGeometry geometry = PlaceGeometry(FrameTime(frame));
    std::vector<int> all(geometry.rects.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    const Hit hit = Cast(geometry, all, *ray);
    result.primitive = hit.primitive;
    result.depth_m = hit.depth;
    if (hit.primitive >= 0 && primitives_[hit.primitive].marker >= 0)
      result.marker_id = markers_[primitives_[hit.primitive].marker].id;
    return result;
  }

 private:
  void AddSurface(const Rigid3d& parent_from_rect, int parent, double width, double height,
                  const TextureSpec& texture, uint32_t salt) {
    Primitive p;
    p.parent_from_rect = parent_from_rect;
    p.parent = parent;
    p.half_u = width / 2;
    p.half_v = height / 2;
    p.texture = static_cast<int>(textures_.size());
    textures_.emplace_back(texture, width, height, salt);
    primitives_.push_back(p);
  }
  void AddSurface(const SurfaceSpec& s, uint32_t salt) {
    AddSurface(s.world_from_surface, -1, s.width_m, s.height_m, s.texture, salt);
    primitives_.back().emission = static_cast<float>(s.emission);
  }

  void AddBox(const Rigid3d& parent_from_box, int parent, const Eigen::Vector3d& size,
              const TextureSpec& texture, uint32_t salt) {
    // Six outward-facing faces; face frame z = outward normal.
    const Eigen::Vector3d h = size / 2;
    struct Face { Eigen::Matrix3d axes; double offset, w, hgt; };
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d ex = I.col(0), ey = I.col(1), ez = I.col(2);
    auto frame = [](const Eigen::Vector3d& u, const Eigen::Vector3d& v, const Eigen::Vector3d& n) {
      Eigen::Matrix3d m;
      m << u, v, n;
      return m;
    };
    const Face faces[6] = {{frame(ey, ez, ex), h.x(), size.y(), size.z()},
                           {frame(-ey, ez, -ex), h.x(), size.y(), size.z()},
                           {frame(-ex, ez, ey), h.y(), size.x(), size.z()},
                           {frame(ex, ez, -ey), h.y(), size.x(), size.z()},
                           {frame(ex, ey, ez), h.z(), size.x(), size.y()},
                           {frame(ex, -ey, -ez), h.z(), size.x(), size.y()}};
    for (int f = 0; f < 6; ++f) {
      const Rigid3d box_from_face(Eigen::Quaterniond(faces[f].axes),
                                  faces[f].axes.col(2) * faces[f].offset);
      AddSurface(parent_from_box * box_from_face, parent, faces[f].w, faces[f].hgt, texture,
                 salt * 8 + f);
      primitives_.back().two_sided = false;
    }
  }

  void AddMarker(const MarkerSpec& spec, int constellation) {
    MarkerInfo info;
    info.id = spec.id;
    info.side_m = spec.side_m;
    info.constellation = constellation;
    info.parent_from_marker = spec.parent_from_marker;
    info.covered_until_s = spec.covered_until_s;
    info.pattern = MakeMarkerPattern(scene_.dictionary, spec.id);
    info.cell_m = spec.side_m / info.pattern.cells;
    info.quiet = scene_.render.quiet_zone_cells;
    info.grid = info.pattern.cells + 2 * info.quiet;
    Primitive p;
    p.parent_from_rect = spec.parent_from_marker;
    p.parent = constellation;
    p.half_u = p.half_v = info.grid * info.cell_m / 2;
    p.two_sided = false;
    p.marker = static_cast<int>(markers_.size());
    markers_.push_back(std::move(info));
    primitives_.push_back(p);
  }

  void BuildPrimitives() {
    uint32_t salt = 1;
    for (const SurfaceSpec& s : scene_.surfaces) AddSurface(s, salt++);
    for (const BoxSpec& b : scene_.boxes) AddBox(b.world_from_box, -1, b.size_m, b.texture, salt++);
    for (const MarkerSpec& m : scene_.markers) AddMarker(m, -1);
    for (size_t c = 0; c < scene_.constellations.size(); ++c) {
      const ConstellationSpec& spec = scene_.constellations[c];
      AddBox(Rigid3d(), static_cast<int>(c), spec.body_size_m, spec.texture, salt++);
      for (const MarkerSpec& m : spec.markers) AddMarker(m, static_cast<int>(c));
    }
  }

  void BuildRayTable() {
    const int gw = camera_.width() + 1, gh = camera_.height() + 1;
    corner_rays_.assign(static_cast<size_t>(gw) * gh, Eigen::Vector3d::Zero());
    corner_valid_.assign(corner_rays_.size(), 0);
    for (int y = 0; y < gh; ++y) {
      for (int x = 0; x < gw; ++x) {
        const auto ray = camera_.Unproject(Eigen::Vector2d(x - 0.5, y - 0.5));
        if (!ray) continue;
        corner_rays_[static_cast<size_t>(y) * gw + x] = *ray;
        corner_valid_[static_cast<size_t>(y) * gw + x] = 1;
      }
    }
    tiles_x_ = (camera_.width() + kTile - 1) / kTile;
    tiles_y_ = (camera_.height() + kTile - 1) / kTile;
    // A cone per tile around the rays of its boundary, for culling.
    for (int ty = 0; ty < tiles_y_; ++ty) {
      for (int tx = 0; tx < tiles_x_; ++tx) {
        const int x0 = tx * kTile, y0 = ty * kTile;
        const int x1 = std::min(x0 + kTile, camera_.width()), y1 = std::min(y0 + kTile, camera_.height());
        std::vector<Eigen::Vector3d> boundary;
        for (int x = x0; x <= x1; ++x) {
          boundary.push_back(CornerRay(x, y0));
          boundary.push_back(CornerRay(x, y1));
        }
        for (int y = y0; y <= y1; ++y) {
          boundary.push_back(CornerRay(x0, y));
          boundary.push_back(CornerRay(x1, y));
        }
        Eigen::Vector3d axis = Eigen::Vector3d::Zero();
        for (const auto& r : boundary) axis += r;
        axis = axis.norm() > 1e-9 ? axis.normalized() : Eigen::Vector3d::UnitZ();
        double max_angle = 0.0;
        for (const auto& r : boundary)
          if (r.squaredNorm() > 0.5) max_angle = std::max(max_angle, std::acos(std::clamp(axis.dot(r), -1.0, 1.0)));
        tile_axes_.push_back(axis);
        tile_angles_.push_back(max_angle * 1.05 + 0.002);
      }
    }
  }

  const Eigen::Vector3d& CornerRay(int x, int y) const {
    return corner_rays_[static_cast<size_t>(y) * (camera_.width() + 1) + x];
  }

  FrameGeometry PlaceGeometry(double t) const {
    const Rigid3d camera_from_world = camera_motion_.WorldFromCamera(t).Inverse();
    std::vector<Rigid3d> camera_from_body;
    for (const BodyMotion& body : body_motion_)
      camera_from_body.push_back(camera_from_world * body.WorldFromBody(t));
    FrameGeometry geometry;
    for (const LightSpec& light : scene_.render.lights)
      geometry.lights.push_back(camera_from_world * light.position_m);
    for (size_t i = 0; i < primitives_.size(); ++i) {
      const Primitive& p = primitives_[i];
      const Rigid3d camera_from_rect =
          (p.parent < 0 ? camera_from_world : camera_from_body[p.parent]) * p.parent_from_rect;
      const Eigen::Matrix3d r = camera_from_rect.rotation.toRotationMatrix();
      CameraRect rect;
      rect.centre = camera_from_rect.translation;
      rect.axis_u = r.col(0);
      rect.axis_v = r.col(1);
      rect.normal = r.col(2);
      rect.half_u = p.half_u;
      rect.half_v = p.half_v;
      rect.centre_dot_normal = rect.centre.dot(rect.normal);
      rect.radius = std::hypot(p.half_u, p.half_v);
      rect.primitive = static_cast<int>(i);
      // A blur sample before time 0 must not count as covered when nothing is covered.
      rect.covered = p.marker >= 0 && markers_[p.marker].covered_until_s > 0.0 && t < markers_[p.marker].covered_until_s;
      // Single-sided rectangles seen from behind are invisible.
      if (!p.two_sided && rect.centre_dot_normal >= 0.0) continue;
      geometry.rects.push_back(rect);
    }
    geometry.tile_candidates.resize(tile_axes_.size());
    for (size_t tile = 0; tile < tile_axes_.size(); ++tile) {
      for (size_t i = 0; i < geometry.rects.size(); ++i) {
        const CameraRect& rect = geometry.rects[i];
        const double distance = rect.centre.norm();
        if (distance <= rect.radius) {
          geometry.tile_candidates[tile].push_back(static_cast<int>(i));
          continue;
        }
        const double angle = std::acos(std::clamp(tile_axes_[tile].dot(rect.centre) / distance, -1.0, 1.0));
        if (angle - std::asin(rect.radius / distance) <= tile_angles_[tile])
          geometry.tile_candidates[tile].push_back(static_cast<int>(i));
      }
    }
    return geometry;
  }

  Hit Cast(const FrameGeometry& geometry, const std::vector<int>& candidates,
           const Eigen::Vector3d& ray) const {
    Hit best;
    double best_t = std::numeric_limits<double>::infinity();
    bool best_is_marker = false, best_covered = false;
    double best_u = 0.0, best_v = 0.0;
    int best_rect = -1;
    for (int index : candidates) {
      const CameraRect& rect = geometry.rects[index];
      const double denom = ray.dot(rect.normal);
      if (std::abs(denom) < 1e-12) continue;
      const double t = rect.centre_dot_normal / denom;
      if (t <= 1e-4) continue;
      const bool is_marker = primitives_[rect.primitive].marker >= 0;
      if (is_marker) {
        if (t >= best_t + (best_is_marker ? 0.0 : kMarkerPriorityM)) continue;
      } else if (t >= best_t - (best_is_marker ? kMarkerPriorityM : 0.0)) {
        continue;
      }
      const Eigen::Vector3d local = t * ray - rect.centre;
      const double u = local.dot(rect.axis_u);
      const double v = local.dot(rect.axis_v);
      if (std::abs(u) > rect.half_u || std::abs(v) > rect.half_v) continue;
      best_t = t;
      best_is_marker = is_marker;
      best_covered = rect.covered;
      best_rect = index;
      best.primitive = rect.primitive;
      best_u = u + rect.half_u;
      best_v = v;
    }
    if (best.primitive < 0) return best;
    best.depth = best_t;
    const Primitive& p = primitives_[best.primitive];
    const float shade = Shade(geometry, geometry.rects[best_rect], best_t * ray);
    if (p.marker < 0) {
      best.label = static_cast<int64_t>(best.primitive) << 16;
      best.albedo = textures_[p.texture].Sample(best_u, best_v + p.half_v) * shade + p.emission;
      return best;
    }
    const MarkerInfo& m = markers_[p.marker];
    if (best_covered) {  // one white region: no cells, no edges inside
      best.label = static_cast<int64_t>(best.primitive) << 16;
      best.albedo = static_cast<float>(scene_.render.marker_white) * shade;
      return best;
    }
    // Marker: x right, y up in the marker frame; printed rows run from the top (y = +half).
    const int col = std::clamp(static_cast<int>(best_u / m.cell_m), 0, m.grid - 1);
    const int row = std::clamp(static_cast<int>((p.half_v - best_v) / m.cell_m), 0, m.grid - 1);
    best.label = (static_cast<int64_t>(best.primitive) << 16) + row * m.grid + col;
    const int pc = col - m.quiet, pr = row - m.quiet;
    const bool inside = pc >= 0 && pr >= 0 && pc < m.pattern.cells && pr < m.pattern.cells;
    const bool white = !inside || m.pattern.IsWhite(pc, pr);
    best.albedo = static_cast<float>(white ? scene_.render.marker_white : scene_.render.marker_black) * shade;
    return best;
  }

  // Light reaching `point` on `rect` (camera frame): 1 without point lights, else the
  // ambient part plus each light's cosine falloff with the squared distance (no shadows).
  float Shade(const FrameGeometry& geometry, const CameraRect& rect, const Eigen::Vector3d& point) const {
    if (geometry.lights.empty()) return 1.0f;
    // The lit side of a two-sided surface is the one the camera sees.
    const Eigen::Vector3d normal = rect.normal.dot(point) > 0.0 ? -rect.normal : rect.normal;
    double light = scene_.render.ambient;
    for (size_t i = 0; i < geometry.lights.size(); ++i) {
      const Eigen::Vector3d to_light = geometry.lights[i] - point;
      const double d2 = std::max(to_light.squaredNorm(), 1e-4);
      const double cosine = normal.dot(to_light) / std::sqrt(d2);
      if (cosine > 0.0) light += scene_.render.lights[i].intensity * cosine / d2;
    }
    return static_cast<float>(light);
  }

  void RenderAlbedo(const FrameGeometry& geometry, std::vector<float>* out) const {
    const int width = camera_.width(), height = camera_.height();
    const int gw = width + 1;
    std::vector<Hit> corners(static_cast<size_t>(gw) * (height + 1));
    const int supersampling = std::max(1, scene_.render.supersampling);

    // Tile rows are shared out in an interleaved, fixed pattern; each pixel is written by
    // exactly one thread, so the result does not depend on the thread count.
    auto corner_pass = [&](int worker) {
      for (int ty = worker; ty < tiles_y_; ty += num_threads_) {
        for (int tx = 0; tx < tiles_x_; ++tx) {
          const auto& candidates = geometry.tile_candidates[ty * tiles_x_ + tx];
          const int y_end = ty == tiles_y_ - 1 ? height : (ty + 1) * kTile - 1;
          const int x_end = tx == tiles_x_ - 1 ? width : (tx + 1) * kTile - 1;
          for (int y = ty * kTile; y <= y_end; ++y) {
            for (int x = tx * kTile; x <= x_end; ++x) {
              const size_t i = static_cast<size_t>(y) * gw + x;
              if (corner_valid_[i]) corners[i] = Cast(geometry, candidates, corner_rays_[i]);
            }
          }
        }
      }
    };
    auto pixel_pass = [&](int worker) {
      for (int ty = worker; ty < tiles_y_; ty += num_threads_) {
        for (int tx = 0; tx < tiles_x_; ++tx) {
          const auto& candidates = geometry.tile_candidates[ty * tiles_x_ + tx];
          for (int y = ty * kTile; y < std::min((ty + 1) * kTile, height); ++y) {
            for (int x = tx * kTile; x < std::min((tx + 1) * kTile, width); ++x) {
              const Hit& a = corners[static_cast<size_t>(y) * gw + x];
              const Hit& b = corners[static_cast<size_t>(y) * gw + x + 1];
              const Hit& c = corners[static_cast<size_t>(y + 1) * gw + x];
              const Hit& d = corners[static_cast<size_t>(y + 1) * gw + x + 1];
              float value;
              if (a.label == b.label && a.label == c.label && a.label == d.label) {
                value = 0.25f * (a.albedo + b.albedo + c.albedo + d.albedo);
              } else {
                double sum = 0.0;
                for (int sy = 0; sy < supersampling; ++sy) {
                  for (int sx = 0; sx < supersampling; ++sx) {
                    const Eigen::Vector2d sample(x - 0.5 + (sx + 0.5) / supersampling,
                                                 y - 0.5 + (sy + 0.5) / supersampling);
                    const auto ray = camera_.Unproject(sample);
                    if (ray) sum += Cast(geometry, candidates, *ray).albedo;
                  }
                }
                value = static_cast<float>(sum / (supersampling * supersampling));
              }
              (*out)[static_cast<size_t>(y) * width + x] += value;
            }
          }
        }
      }
    };
    RunWorkers(corner_pass);
    RunWorkers(pixel_pass);
  }

  template <typename Work>
  void RunWorkers(const Work& work) const {
    if (num_threads_ == 1) {
      work(0);
      return;
    }
    std::vector<std::thread> threads;
    for (int w = 0; w < num_threads_; ++w) threads.emplace_back(work, w);
    for (auto& thread : threads) thread.join();
  }

  Scene scene_;
  Camera camera_;
  CameraMotion camera_motion_;
  std::vector<BodyMotion> body_motion_;
  int num_threads_;
  std::vector<Primitive> primitives_;
  std::vector<Texture> textures_;
  std::vector<MarkerInfo> markers_;
  std::vector<Eigen::Vector3d> corner_rays_;
  std::vector<uint8_t> corner_valid_;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<Eigen::Vector3d> tile_axes_;
  std::vector<double> tile_angles_;
};

Renderer::Renderer(const Scene& scene, int num_threads)
    : impl_(std::make_unique<Impl>(scene, num_threads)) {}
Renderer::~Renderer() = default;
const Camera& Renderer::camera() const { return impl_->camera(); }
int Renderer::num_frames() const { return impl_->num_frames(); }
FrameTruth Renderer::Truth(int frame) const { return impl_->Truth(frame); }
std::vector<MarkerTruth> Renderer::Markers(int frame) const { return impl_->Markers(frame); }
Image Renderer::Render(int frame) const { return impl_->Render(frame); }
ProbeHit Renderer::Probe(int frame, const Eigen::Vector2d& pixel) const {
  return impl_->Probe(frame, pixel);
}

}  // namespace monotag::synth
