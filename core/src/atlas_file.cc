#include "monotag/core/atlas_file.h"

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "byte_stream.h"
#include "monotag/core/file_io.h"
#include "monotag/core/hash.h"
#include "monotag/core/version.h"

namespace monotag {
namespace {

constexpr char kMagic[8] = {'M', 'T', 'A', 'T', 'L', 'A', 'S', '\0'};
constexpr size_t kHeaderBytes = 32;

// ---- encoding ----

void PutPose(ByteWriter* out, const Rigid3d& pose) {
  for (const double v : {pose.rotation.w(), pose.rotation.x(), pose.rotation.y(), pose.rotation.z()}) out->Put(v);
  for (int i = 0; i < 3; ++i) out->Put(pose.translation[i]);
}

void PutIds(ByteWriter* out, const std::set<KeyFrameId>& ids) {
  out->Put<uint64_t>(ids.size());
  for (const KeyFrameId id : ids) out->Put<int64_t>(id.value());
}

void PutWeights(ByteWriter* out, const FlatMap<KeyFrameId, int>& weights) {
  out->Put<uint64_t>(weights.size());
  for (const auto& [id, w] : weights) {
    out->Put<int64_t>(id.value());
    out->Put<int32_t>(w);
  }
}

void PutKeyFrameMarker(ByteWriter* out, const KeyFrameMarker& m) {
  out->Put<int32_t>(m.id);
  out->Put(m.side_m);
  for (const Eigen::Vector2d& c : m.corners_px) out->Put(c.x()), out->Put(c.y());
  out->Put(m.weight);
  out->Put<uint8_t>(m.accepted);
  out->Put<uint8_t>(m.resolved);
  out->Put<uint64_t>(m.camera_from_marker.size());
  for (const Rigid3d& pose : m.camera_from_marker) PutPose(out, pose);
  out->Put(m.rms_px);
}

void PutKeyFrame(ByteWriter* out, const KeyFrame& kf) {
  out->Put<int64_t>(kf.id.value());
  out->Put<int64_t>(kf.frame.value());
  out->Put<int64_t>(kf.timestamp_ns);
  PutPose(out, kf.camera_from_world);
  out->Put<uint64_t>(kf.keypoints.size());
  for (size_t i = 0; i < kf.keypoints.size(); ++i) {
    const KeyPointObservation& k = kf.keypoints[i];
    out->Put(k.pixel.x()), out->Put(k.pixel.y());
    out->Put(k.bearing.x()), out->Put(k.bearing.y()), out->Put(k.bearing.z());
    out->Put<int32_t>(k.octave);
    out->Put<float>(k.angle_rad);
    out->PutBytes(k.descriptor.data(), k.descriptor.size());
    out->Put<int64_t>(kf.point_of_keypoint[i].value());
  }
  out->Put<int64_t>(kf.parent.value());
  PutIds(out, kf.children);
  PutWeights(out, kf.covisibility);
  PutIds(out, kf.loop_edges);
  out->Put<uint64_t>(kf.markers.size());
  for (const KeyFrameMarker& m : kf.markers) PutKeyFrameMarker(out, m);
}

void PutMap(ByteWriter* out, const Map& map) {
  out->Put<int64_t>(map.id().value());
  out->Put<int32_t>(map.revision());
  out->Put<uint8_t>(map.metric());
  out->Put<int64_t>(map.scale_contradicted_from().value());
  out->Put<uint64_t>(map.keyframes().size());
  for (const auto& [id, kf] : map.keyframes()) PutKeyFrame(out, kf);
  out->Put<uint64_t>(map.map_points().size());
  for (const auto& [id, p] : map.map_points()) {
    out->Put<int64_t>(p.id.value());
    for (int i = 0; i < 3; ++i) out->Put(p.position_world[i]);
    out->PutBytes(p.descriptor.data(), p.descriptor.size());
    PutWeights(out, p.observations);
    out->Put<int64_t>(p.reference.value());
    out->Put<int32_t>(p.times_visible);
    out->Put<int32_t>(p.times_found);
  }
  out->Put<uint64_t>(map.markers().size());
  for (const auto& [id, m] : map.markers()) {
    out->Put<int32_t>(m.id);
    out->Put(m.side_m);
    PutPose(out, m.world_from_marker);
    out->Put<uint8_t>(m.registered);
    out->Put<uint8_t>(m.closure_checked);
    out->Put<uint8_t>(m.side_contradicted);
    out->Put(m.measured_side_m);
  }
}

// ---- decoding (every value checked before use) ----

struct Decoder {
  ByteReader in;
  const AtlasProvenance* provenance = nullptr;

  bool GetBool(const char* what) {
    const uint8_t v = in.Get<uint8_t>(what);
    if (v > 1) in.Fail(std::string(what) + " is " + std::to_string(v) + ", not 0 or 1");
    return v == 1;
  }
  int32_t GetNonNegative(const char* what) {
    const int32_t v = in.Get<int32_t>(what);
    if (v < 0) in.Fail(std::string(what) + " is negative (" + std::to_string(v) + ")");
    return v;
  }
  Rigid3d GetPose(const char* what) {
    std::array<double, 7> v;
    for (double& x : v) x = in.GetFinite(what);
    const Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
    if (std::abs(q.norm() - 1.0) > 1e-6) in.Fail(std::string(what) + " has a rotation that is not a unit quaternion");
    return Rigid3d(q, Eigen::Vector3d(v[4], v[5], v[6]));
  }
  template <typename Id>
  Id GetId(const char* what) {
    const int64_t v = in.Get<int64_t>(what);
    if (v < -1) in.Fail(std::string(what) + " is " + std::to_string(v));
    return Id(v);
  }
  std::set<KeyFrameId> GetIds(const char* what) {
    std::set<KeyFrameId> ids;
    const size_t n = in.GetCount(8, what);
    for (size_t i = 0; i < n; ++i)
      if (!ids.insert(GetId<KeyFrameId>(what)).second) in.Fail(std::string(what) + " lists a keyframe twice");
    return ids;
  }
  FlatMap<KeyFrameId, int> GetWeights(const char* what) {
    FlatMap<KeyFrameId, int> weights;
    const size_t n = in.GetCount(12, what);
    for (size_t i = 0; i < n; ++i) {
      const KeyFrameId id = GetId<KeyFrameId>(what);
      if (weights.count(id)) in.Fail(std::string(what) + " lists a keyframe twice");
      weights[id] = in.Get<int32_t>(what);
    }
    return weights;
  }

  KeyFrameMarker GetKeyFrameMarker() {
    KeyFrameMarker m;
    m.id = in.Get<int32_t>("a keyframe's marker id");
    m.side_m = in.GetFinite("a keyframe's marker side");
    for (Eigen::Vector2d& c : m.corners_px) {
      c.x() = in.GetFinite("a marker corner");
      c.y() = in.GetFinite("a marker corner");
    }
    m.weight = in.GetFinite("a marker weight");
    m.accepted = GetBool("a marker's accepted flag");
    m.resolved = GetBool("a marker's resolved flag");
    const size_t n = in.GetCount(56, "a marker's pose hypotheses");
    for (size_t i = 0; i < n; ++i) m.camera_from_marker.push_back(GetPose("a marker pose hypothesis"));
    if (m.resolved && m.camera_from_marker.empty()) in.Fail("a resolved marker has no pose");
    m.rms_px = in.GetFinite("a marker's RMS");
    return m;
  }

  KeyFrame GetKeyFrame() {
    KeyFrame kf;
    kf.id = GetId<KeyFrameId>("a keyframe id");
    kf.frame = GetId<FrameId>("a keyframe's frame index");
    kf.timestamp_ns = in.Get<int64_t>("a keyframe's timestamp");
    kf.camera_from_world = GetPose("a keyframe pose");
    const size_t n = in.GetCount(92, "a keyframe's keypoints");
    kf.keypoints.resize(n);
    kf.point_of_keypoint.resize(n);
    const Camera& camera = *provenance->camera;
    for (size_t i = 0; i < n; ++i) {
      KeyPointObservation& k = kf.keypoints[i];
      k.pixel.x() = in.GetFinite("a keypoint");
      k.pixel.y() = in.GetFinite("a keypoint");
      if (k.pixel.x() < -1.0 || k.pixel.y() < -1.0 || k.pixel.x() > camera.width() || k.pixel.y() > camera.height())
        in.Fail("a keypoint lies outside the " + std::to_string(camera.width()) + "x" +
                std::to_string(camera.height()) + " image");
      for (int j = 0; j < 3; ++j) k.bearing[j] = in.GetFinite("a keypoint bearing");
      if (std::abs(k.bearing.norm() - 1.0) > 1e-6) in.Fail("a keypoint bearing is not a unit vector");
      k.octave = in.Get<int32_t>("a keypoint octave");
      if (k.octave < 0 || k.octave >= provenance->orb_levels)
        in.Fail("a keypoint octave is " + std::to_string(k.octave) + ", outside the " +
                std::to_string(provenance->orb_levels) + " pyramid levels");
      k.angle_rad = in.Get<float>("a keypoint angle");
      if (!std::isfinite(k.angle_rad)) in.Fail("a keypoint angle is not finite");
      in.GetBytes(k.descriptor.data(), k.descriptor.size(), "a keypoint descriptor");
      kf.point_of_keypoint[i] = GetId<MapPointId>("a keypoint's point");
    }
    kf.parent = GetId<KeyFrameId>("a keyframe parent");
    kf.children = GetIds("a keyframe's children");
    kf.covisibility = GetWeights("a keyframe's covisibility");
    kf.loop_edges = GetIds("a keyframe's loop edges");
    const size_t markers = in.GetCount(113, "a keyframe's markers");
    for (size_t i = 0; i < markers; ++i) kf.markers.push_back(GetKeyFrameMarker());
    return kf;
  }

  MapParts GetMap(size_t index) {
    MapParts parts;
    parts.id = GetId<MapId>("a map id");
    if (parts.id.value() != static_cast<int64_t>(index))
      in.Fail("map " + std::to_string(index) + " has id " + std::to_string(parts.id.value()));
    parts.revision = GetNonNegative("a map revision");
    parts.metric = GetBool("a map's metric flag");
    parts.scale_contradicted_from = GetId<KeyFrameId>("a map's scale contradiction");
    const size_t keyframes = in.GetCount(160, "a map's keyframes");
    for (size_t i = 0; i < keyframes; ++i) {
      KeyFrame kf = GetKeyFrame();
      const KeyFrameId id = kf.id;
      if (!parts.keyframes.emplace(id, std::move(kf)).second)
        in.Fail("keyframe " + std::to_string(id.value()) + " is stored twice");
    }
    const size_t points = in.GetCount(88, "a map's points");
    for (size_t i = 0; i < points; ++i) {
      MapPoint p;
      p.id = GetId<MapPointId>("a point id");
      for (int j = 0; j < 3; ++j) p.position_world[j] = in.GetFinite("a point position");
      in.GetBytes(p.descriptor.data(), p.descriptor.size(), "a point descriptor");
      p.observations = GetWeights("a point's observations");
      p.reference = GetId<KeyFrameId>("a point's reference keyframe");
      p.times_visible = GetNonNegative("a point's visibility count");
      p.times_found = GetNonNegative("a point's match count");
      const MapPointId id = p.id;
      if (!parts.points.emplace(id, std::move(p)).second)
        in.Fail("point " + std::to_string(id.value()) + " is stored twice");
    }
    const size_t markers = in.GetCount(79, "a map's markers");
    for (size_t i = 0; i < markers; ++i) {
      MarkerLandmark m;
      m.id = in.Get<int32_t>("a marker id");
      m.side_m = in.GetFinite("a marker side");
      m.world_from_marker = GetPose("a marker pose");
      m.registered = GetBool("a marker's registered flag");
      m.closure_checked = GetBool("a marker's closure flag");
      m.side_contradicted = GetBool("a marker's side flag");
      m.measured_side_m = in.GetFinite("a marker's measured side");
      const int id = m.id;
      if (!parts.markers.emplace(id, m).second) in.Fail("marker " + std::to_string(id) + " is stored twice");
    }
    return parts;
  }
};

AtlasProvenance GetProvenance(ByteReader* in) {
  AtlasProvenance p;
  const std::string model_name = in->GetString("the camera model");
  const auto model = ParseCameraModel(model_name);
  if (!model) in->Fail("the camera model '" + model_name + "' is unknown");
  const int32_t width = in->Get<int32_t>("the image width");
  const int32_t height = in->Get<int32_t>("the image height");
  if (width <= 0 || height <= 0 || width > 100000 || height > 100000)
    in->Fail("the image size " + std::to_string(width) + "x" + std::to_string(height) + " is implausible");
  std::vector<double> params(in->GetCount(8, "the camera parameters"));
  for (double& v : params) v = in->GetFinite("a camera parameter");
  try {
    p.camera.emplace(*model, width, height, params);
  } catch (const Error& e) {
    in->Fail(std::string("its camera is invalid: ") + e.what());
  }
  p.marker_dictionary = in->GetString("the marker dictionary");
  p.orb_levels = in->Get<int32_t>("the ORB pyramid levels");
  if (p.orb_levels < 1 || p.orb_levels > 32) in->Fail("the ORB pyramid has " + std::to_string(p.orb_levels) + " levels");
  p.orb_scale_factor = in->GetFinite("the ORB scale factor");
  if (!(p.orb_scale_factor > 1.0 && p.orb_scale_factor < 4.0))
    in->Fail("the ORB scale factor " + std::to_string(p.orb_scale_factor) + " is out of range");
  p.made_from = in->GetString("the source recording");
  p.monotag_version = in->GetString("the writer's version");
  return p;
}

uint64_t Checksum(const char* data, size_t size) {
  Fnv1aHash hash;
  hash.Add(data, size);
  return hash.value();
}

std::string Hex(uint64_t value) {
  std::ostringstream s;
  s << std::hex;
  s.width(16);
  s.fill('0');
  s << value;
  return s.str();
}

bool Near(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b)); }

}  // namespace

std::string EncodeAtlas(const Atlas& atlas, const AtlasProvenance& provenance) {
  MONOTAG_CHECK(provenance.camera.has_value(), "an Atlas file needs the camera it was made with");
  ByteWriter payload;
  const Camera& camera = *provenance.camera;
  payload.PutString(CameraModelName(camera.model()));
  payload.Put<int32_t>(camera.width());
  payload.Put<int32_t>(camera.height());
  payload.Put<uint64_t>(camera.params().size());
  for (const double v : camera.params()) payload.Put(v);
  payload.PutString(provenance.marker_dictionary);
  payload.Put<int32_t>(provenance.orb_levels);
  payload.Put(provenance.orb_scale_factor);
  payload.PutString(provenance.made_from);
  payload.PutString(provenance.monotag_version);
  payload.Put<uint64_t>(atlas.maps().size());
  for (const auto& map : atlas.maps()) PutMap(&payload, *map);

  ByteWriter file;
  file.PutBytes(kMagic, sizeof(kMagic));
  file.Put<uint32_t>(kAtlasFileVersion);
  file.Put<uint32_t>(0);
  file.Put<uint64_t>(payload.bytes().size());
  file.Put<uint64_t>(Checksum(payload.bytes().data(), payload.bytes().size()));
  file.PutBytes(payload.bytes().data(), payload.bytes().size());
  return file.bytes();
}

void WriteAtlasFile(const std::string& path, const Atlas& atlas, const AtlasProvenance& provenance) {
  WriteFileAtomically(path, EncodeAtlas(atlas, provenance));
}

LoadedAtlas DecodeAtlas(const std::string& bytes, const std::string& name) {
  const std::string what = "atlas file '" + name + "'";
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw IoError(what + " is not a MonoTag Atlas file (" + std::to_string(bytes.size()) + " bytes, no Atlas header)");
  ByteReader header(bytes.data(), kHeaderBytes, sizeof(kMagic), name);
  const uint32_t version = header.Get<uint32_t>("the version");
  if (version != kAtlasFileVersion)
    throw IoError(what + " has format version " + std::to_string(version) + "; this monotag reads version " +
                  std::to_string(kAtlasFileVersion));
  header.Get<uint32_t>("the reserved field");
  const uint64_t payload_bytes = header.Get<uint64_t>("the payload size");
  const uint64_t checksum = header.Get<uint64_t>("the checksum");
  if (payload_bytes != bytes.size() - kHeaderBytes)
    throw IoError(what + " is truncated or extended: its header says " + std::to_string(payload_bytes) +
                  " payload bytes, the file holds " + std::to_string(bytes.size() - kHeaderBytes));
  const uint64_t actual = Checksum(bytes.data() + kHeaderBytes, payload_bytes);
  if (actual != checksum)
    throw IoError(what + " is corrupted: its checksum is " + Hex(actual) + ", its header says " + Hex(checksum));

  LoadedAtlas loaded;
  loaded.file_bytes = bytes.size();
  loaded.checksum = Hex(checksum);
  Decoder decoder{ByteReader(bytes.data(), bytes.size(), kHeaderBytes, name)};
  loaded.provenance = GetProvenance(&decoder.in);
  decoder.provenance = &loaded.provenance;
  const size_t maps = decoder.in.GetCount(37, "the map count");
  for (size_t i = 0; i < maps; ++i) {
    MapParts parts = decoder.GetMap(i);
    if (const auto why = MapPartsInconsistency(parts))
      throw IoError(what + " is inconsistent: in " + MapName(static_cast<int>(i)) + ", " + *why);
    loaded.atlas.Adopt(Map::FromParts(std::move(parts)));
  }
  if (!decoder.in.at_end()) decoder.in.Fail("bytes follow the last map");
  return loaded;
}

LoadedAtlas ReadAtlasFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read atlas file '" + path + "'");
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw IoError("cannot read atlas file '" + path + "'");
  return DecodeAtlas(content.str(), path);
}

void CheckAtlasMatchesRun(const LoadedAtlas& loaded, const std::string& name, const Camera& camera,
                          const std::string& dictionary, int orb_levels, double orb_scale_factor) {
  const std::string what = "atlas file '" + name + "'";
  const Camera& saved = *loaded.provenance.camera;
  std::string differs;
  if (saved.model() != camera.model())
    differs = std::string("model ") + CameraModelName(saved.model()) + " vs " + CameraModelName(camera.model());
  else if (saved.width() != camera.width() || saved.height() != camera.height())
    differs = "image size " + std::to_string(saved.width()) + "x" + std::to_string(saved.height()) + " vs " +
              std::to_string(camera.width()) + "x" + std::to_string(camera.height());
  else
    for (size_t i = 0; i < saved.params().size() && differs.empty(); ++i)
      if (!Near(saved.params()[i], camera.params()[i]))
        differs = "parameter " + std::to_string(i) + " " + std::to_string(saved.params()[i]) + " vs " +
                  std::to_string(camera.params()[i]);
  if (!differs.empty())
    throw IoError(what + " was made with another calibration than this run's (" + differs +
                  "): its maps cannot be used with this camera");
  if (!dictionary.empty() && !loaded.provenance.marker_dictionary.empty() &&
      dictionary != loaded.provenance.marker_dictionary)
    throw IoError(what + " was made with marker dictionary " + loaded.provenance.marker_dictionary +
                  ", this run uses " + dictionary + ": its anchor ids mean other markers");
  if (orb_levels != loaded.provenance.orb_levels || !Near(orb_scale_factor, loaded.provenance.orb_scale_factor))
    throw IoError(what + " was made with an ORB pyramid of " + std::to_string(loaded.provenance.orb_levels) +
                  " levels at scale " + std::to_string(loaded.provenance.orb_scale_factor) + ", this run uses " +
                  std::to_string(orb_levels) + " at " + std::to_string(orb_scale_factor));
}

}  // namespace monotag
