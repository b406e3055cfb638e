#include "monotag/synth/scene_json.h"

#include <nlohmann/json.hpp>
#include <set>

#include "monotag/core/errors.h"
#include "monotag/core/json_fields.h"
#include "monotag/core/json_geometry.h"

namespace monotag::synth {
namespace {

using nlohmann::json;

using Fields = JsonFields;

json VectorJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json TextureJson(const TextureSpec& t) {
  return {{"type", t.type},   {"seed", t.seed},         {"texel_m", t.texel_m},
          {"mean", t.mean},   {"contrast", t.contrast}, {"feature_scales_m", t.feature_scales_m}};
}

TextureSpec TextureFrom(const json& j, const std::string& path) {
  TextureSpec t;
  Fields f(j, path);
  f.Get("type", &t.type);
  f.Get("seed", &t.seed);
  f.Get("texel_m", &t.texel_m);
  f.Get("mean", &t.mean);
  f.Get("contrast", &t.contrast);
  f.Get("feature_scales_m", &t.feature_scales_m);
  f.Finish();
  return t;
}

json MarkerJson(const MarkerSpec& m, const char* pose_key) {
  json j = {{"id", m.id}, {"side_m", m.side_m}, {pose_key, PoseToJson(m.parent_from_marker)}};
  if (m.covered_until_s > 0.0) j["covered_until_s"] = m.covered_until_s;
  return j;
}

MarkerSpec MarkerFrom(const json& j, const std::string& path, const char* pose_key) {
  MarkerSpec m;
  Fields f(j, path);
  f.Get("id", &m.id);
  f.Get("side_m", &m.side_m);
  f.Get("covered_until_s", &m.covered_until_s);
  if (const json* pose = f.Child(pose_key)) m.parent_from_marker = PoseFromJson(*pose, f.Path(pose_key));
  f.Finish();
  return m;
}

Eigen::Vector3d VectorFrom(Fields& f, const char* key, const Eigen::Vector3d& fallback) {
  const json* child = f.Child(key);
  return child ? Vector3FromJson(*child, f.Path(key)) : fallback;
}

template <typename T, typename Reader>
std::vector<T> ArrayFrom(Fields& f, const char* key, Reader reader) {
  std::vector<T> result;
  const json* child = f.Child(key);
  if (!child) return result;
  if (!child->is_array()) throw ConfigError(f.Path(key) + ": expected an array");
  for (size_t i = 0; i < child->size(); ++i)
    result.push_back(reader((*child)[i], f.Path(key) + "[" + std::to_string(i) + "]"));
  return result;
}

}  // namespace

json SceneToJson(const Scene& scene) {
  json j;
  j["schema"] = "monotag.scene/1";
  j["name"] = scene.name;
  j["seed"] = scene.seed;
  j["fps"] = scene.fps;
  j["frames"] = scene.frames;
  j["dictionary"] = scene.dictionary;
  j["camera"] = {{"model", scene.camera.model},
                 {"width", scene.camera.width},
                 {"height", scene.camera.height},
                 {"hfov_deg", scene.camera.hfov_deg},
                 {"distortion", scene.camera.distortion}};
  j["surfaces"] = json::array();
  for (const SurfaceSpec& s : scene.surfaces)
    j["surfaces"].push_back({{"name", s.name},
                             {"world_from_surface", PoseToJson(s.world_from_surface)},
                             {"width_m", s.width_m},
                             {"height_m", s.height_m},
                             {"texture", TextureJson(s.texture)}});
  for (size_t i = 0; i < scene.surfaces.size(); ++i)
    if (scene.surfaces[i].emission != 0.0) j["surfaces"][i]["emission"] = scene.surfaces[i].emission;
  j["boxes"] = json::array();
  for (const BoxSpec& b : scene.boxes)
    j["boxes"].push_back({{"name", b.name},
                          {"world_from_box", PoseToJson(b.world_from_box)},
                          {"size_m", VectorJson(b.size_m)},
                          {"texture", TextureJson(b.texture)}});
  j["markers"] = json::array();
  for (const MarkerSpec& m : scene.markers) j["markers"].push_back(MarkerJson(m, "world_from_marker"));
  j["constellations"] = json::array();
  for (const ConstellationSpec& c : scene.constellations) {
    json cj = {{"name", c.name}, {"body_size_m", VectorJson(c.body_size_m)},
               {"texture", TextureJson(c.texture)}, {"markers", json::array()}, {"path", json::array()}};
    for (const MarkerSpec& m : c.markers) cj["markers"].push_back(MarkerJson(m, "body_from_marker"));
    for (const BodyWaypoint& w : c.path)
      cj["path"].push_back({{"t_s", w.t_s}, {"position_m", VectorJson(w.position_m)}, {"rpy_deg", VectorJson(w.rpy_deg)}});
    j["constellations"].push_back(cj);
  }
  j["camera_path"] = json::array();
  for (const CameraWaypoint& w : scene.camera_path)
    j["camera_path"].push_back({{"t_s", w.t_s}, {"position_m", VectorJson(w.position_m)}, {"look_at_m", VectorJson(w.look_at_m)}});
  j["jitter"] = {{"rotation_deg", scene.jitter.rotation_deg},
                 {"translation_m", scene.jitter.translation_m},
                 {"seed", scene.jitter.seed}};
  const RenderSpec& r = scene.render;
  j["render"] = {{"supersampling", r.supersampling},
                 {"noise_sigma", r.noise_sigma},
                 {"motion_blur_samples", r.motion_blur_samples},
                 {"exposure_s", r.exposure_s},
                 {"brightness_amplitude", r.brightness_amplitude},
                 {"brightness_period_s", r.brightness_period_s},
                 {"marker_black", r.marker_black},
                 {"marker_white", r.marker_white},
                 {"quiet_zone_cells", r.quiet_zone_cells},
                 {"light", r.light}};
  // Written only when used, so scenes without point lights keep their files.
  if (!r.lights.empty()) {
    j["render"]["ambient"] = r.ambient;
    j["render"]["lights"] = json::array();
    for (const LightSpec& light : r.lights)
      j["render"]["lights"].push_back({{"position_m", VectorJson(light.position_m)}, {"intensity", light.intensity}});
  }
  return j;
}

Scene SceneFromJson(const json& j) {
  Scene scene;
  Fields f(j, "scene");
  std::string schema;
  f.Get("schema", &schema);
  if (schema != "monotag.scene/1") throw ConfigError("scene.schema must be 'monotag.scene/1'");
  f.Get("name", &scene.name);
  f.Get("seed", &scene.seed);
  f.Get("fps", &scene.fps);
  f.Get("frames", &scene.frames);
  f.Get("dictionary", &scene.dictionary);
  if (const json* c = f.Child("camera")) {
    Fields cf(*c, "scene.camera");
    cf.Get("model", &scene.camera.model);
    cf.Get("width", &scene.camera.width);
    cf.Get("height", &scene.camera.height);
    cf.Get("hfov_deg", &scene.camera.hfov_deg);
    cf.Get("distortion", &scene.camera.distortion);
    cf.Finish();
  }
  scene.surfaces = ArrayFrom<SurfaceSpec>(f, "surfaces", [](const json& sj, const std::string& path) {
    SurfaceSpec s;
    Fields sf(sj, path);
    sf.Get("name", &s.name);
    if (const json* pose = sf.Child("world_from_surface")) s.world_from_surface = PoseFromJson(*pose, sf.Path("world_from_surface"));
    sf.Get("width_m", &s.width_m);
    sf.Get("height_m", &s.height_m);
    if (const json* t = sf.Child("texture")) s.texture = TextureFrom(*t, sf.Path("texture"));
    sf.Get("emission", &s.emission);
    sf.Finish();
    return s;
  });
  scene.boxes = ArrayFrom<BoxSpec>(f, "boxes", [](const json& bj, const std::string& path) {
    BoxSpec b;
    Fields bf(bj, path);
    bf.Get("name", &b.name);
    if (const json* pose = bf.Child("world_from_box")) b.world_from_box = PoseFromJson(*pose, bf.Path("world_from_box"));
    b.size_m = VectorFrom(bf, "size_m", b.size_m);
    if (const json* t = bf.Child("texture")) b.texture = TextureFrom(*t, bf.Path("texture"));
    bf.Finish();
    return b;
  });
  scene.markers = ArrayFrom<MarkerSpec>(f, "markers", [](const json& mj, const std::string& path) {
    return MarkerFrom(mj, path, "world_from_marker");
  });
  scene.constellations = ArrayFrom<ConstellationSpec>(f, "constellations", [](const json& cj, const std::string& path) {
    ConstellationSpec c;
    Fields cf(cj, path);
    cf.Get("name", &c.name);
    c.body_size_m = VectorFrom(cf, "body_size_m", c.body_size_m);
    if (const json* t = cf.Child("texture")) c.texture = TextureFrom(*t, cf.Path("texture"));
    c.markers = ArrayFrom<MarkerSpec>(cf, "markers", [](const json& mj, const std::string& p) {
      return MarkerFrom(mj, p, "body_from_marker");
    });
    c.path = ArrayFrom<BodyWaypoint>(cf, "path", [](const json& wj, const std::string& p) {
      BodyWaypoint w;
      Fields wf(wj, p);
      wf.Get("t_s", &w.t_s);
      w.position_m = VectorFrom(wf, "position_m", w.position_m);
      w.rpy_deg = VectorFrom(wf, "rpy_deg", w.rpy_deg);
      wf.Finish();
      return w;
    });
    cf.Finish();
    return c;
  });
  scene.camera_path = ArrayFrom<CameraWaypoint>(f, "camera_path", [](const json& wj, const std::string& p) {
    CameraWaypoint w;
    Fields wf(wj, p);
    wf.Get("t_s", &w.t_s);
    w.position_m = VectorFrom(wf, "position_m", w.position_m);
    w.look_at_m = VectorFrom(wf, "look_at_m", w.look_at_m);
    wf.Finish();
    return w;
  });
  if (const json* jj = f.Child("jitter")) {
    Fields jf(*jj, "scene.jitter");
    jf.Get("rotation_deg", &scene.jitter.rotation_deg);
    jf.Get("translation_m", &scene.jitter.translation_m);
    jf.Get("seed", &scene.jitter.seed);
    jf.Finish();
  }
  if (const json* rj = f.Child("render")) {
    RenderSpec& r = scene.render;
    Fields rf(*rj, "scene.render");
    rf.Get("supersampling", &r.supersampling);
    rf.Get("noise_sigma", &r.noise_sigma);
    rf.Get("motion_blur_samples", &r.motion_blur_samples);
    rf.Get("exposure_s", &r.exposure_s);
    rf.Get("brightness_amplitude", &r.brightness_amplitude);
    rf.Get("brightness_period_s", &r.brightness_period_s);
    rf.Get("marker_black", &r.marker_black);
    rf.Get("marker_white", &r.marker_white);
    rf.Get("quiet_zone_cells", &r.quiet_zone_cells);
    rf.Get("light", &r.light);
    rf.Get("ambient", &r.ambient);
    r.lights = ArrayFrom<LightSpec>(rf, "lights", [](const json& lj, const std::string& p) {
      LightSpec light;
      Fields lf(lj, p);
      light.position_m = VectorFrom(lf, "position_m", light.position_m);
      lf.Get("intensity", &light.intensity);
      lf.Finish();
      return light;
    });
    rf.Finish();
  }
  f.Finish();
  ValidateScene(scene);
  return scene;
}

void ValidateScene(const Scene& scene) {
  if (!(scene.fps > 0.0)) throw ConfigError("scene.fps must be positive");
  if (scene.frames <= 0) throw ConfigError("scene.frames must be positive");
  if (scene.camera.width < 8 || scene.camera.height < 8 || scene.camera.width > 8192 ||
      scene.camera.height > 8192)
    throw ConfigError("scene.camera: width and height must be in [8, 8192]");
  MakeCamera(scene.camera);  // validates model, fov, distortion
  if (scene.camera_path.empty()) throw ConfigError("scene.camera_path needs at least one waypoint");
  for (size_t i = 1; i < scene.camera_path.size(); ++i) {
    if (!(scene.camera_path[i].t_s > scene.camera_path[i - 1].t_s))
      throw ConfigError("scene.camera_path[" + std::to_string(i) + "].t_s must increase");
    if ((scene.camera_path[i].look_at_m - scene.camera_path[i].position_m).norm() < 1e-6)
      throw ConfigError("scene.camera_path[" + std::to_string(i) + "]: look_at equals position");
  }
  std::set<int> ids;
  auto check_marker = [&](const MarkerSpec& m, const std::string& where) {
    if (!(m.side_m > 0.0)) throw ConfigError(where + ": side_m must be positive");
    if (!ids.insert(m.id).second) throw ConfigError(where + ": marker id " + std::to_string(m.id) + " used twice");
  };
  for (size_t i = 0; i < scene.markers.size(); ++i) check_marker(scene.markers[i], "scene.markers[" + std::to_string(i) + "]");
  std::set<std::string> names;
  for (size_t c = 0; c < scene.constellations.size(); ++c) {
    const ConstellationSpec& spec = scene.constellations[c];
    const std::string where = "scene.constellations[" + std::to_string(c) + "]";
    if (spec.name.empty() || !names.insert(spec.name).second)
      throw ConfigError(where + ": needs a unique name");
    if (spec.path.empty()) throw ConfigError(where + ".path needs at least one waypoint");
    for (size_t i = 0; i < spec.markers.size(); ++i) check_marker(spec.markers[i], where + ".markers[" + std::to_string(i) + "]");
  }
  for (const SurfaceSpec& s : scene.surfaces)
    if (!(s.width_m > 0.0 && s.height_m > 0.0)) throw ConfigError("scene surface '" + s.name + "' needs a positive size");
  if (scene.render.supersampling < 1 || scene.render.supersampling > 16)
    throw ConfigError("scene.render.supersampling must be in [1, 16]");
  if (scene.render.motion_blur_samples < 1) throw ConfigError("scene.render.motion_blur_samples must be >= 1");
  if (scene.render.noise_sigma < 0.0) throw ConfigError("scene.render.noise_sigma must be >= 0");
  if (scene.render.ambient < 0.0) throw ConfigError("scene.render.ambient must be >= 0");
  for (const LightSpec& light : scene.render.lights)
    if (!(light.intensity >= 0.0)) throw ConfigError("scene.render.lights: intensity must be >= 0");
  for (const SurfaceSpec& s : scene.surfaces)
    if (!(s.emission >= 0.0)) throw ConfigError("scene surface '" + s.name + "': emission must be >= 0");
}

}  // namespace monotag::synth
