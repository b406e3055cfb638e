#include "monotag/export/hdf5_export.h"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <vector>

#include "monotag/core/errors.h"

namespace monotag {
namespace {

// Closes an HDF5 handle when it goes out of scope; a negative handle is a failed call.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id_ < 0) throw IoError("HDF5: cannot create " + what);
  }
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw IoError("HDF5: cannot write " + what);
}

// Creation properties without modification times, so that the bytes depend on the data only.
hid_t UntimedCreation(hid_t property_class) {
  const hid_t p = H5Pcreate(property_class);
  H5Pset_obj_track_times(p, false);
  return p;
}

Handle Group(hid_t parent, const std::string& name) {
  Handle properties(UntimedCreation(H5P_GROUP_CREATE), H5Pclose, "group properties");
  return Handle(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, properties, H5P_DEFAULT), H5Gclose, "group " + name);
}

template <typename T>
void Dataset(hid_t group, const std::string& name, hid_t type, const std::vector<T>& values, size_t columns = 1) {
  const hsize_t dims[2] = {values.size() / columns, columns};
  Handle space(H5Screate_simple(columns == 1 ? 1 : 2, dims, nullptr), H5Sclose, "dataspace " + name);
  Handle properties(UntimedCreation(H5P_DATASET_CREATE), H5Pclose, "dataset properties");
  Handle set(H5Dcreate2(group, name.c_str(), type, space, H5P_DEFAULT, properties, H5P_DEFAULT), H5Dclose,
             "dataset " + name);
  if (!values.empty()) Check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), name);
}

Handle StringType() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  Check(H5Tset_size(type, H5T_VARIABLE), "string type");
  Check(H5Tset_cset(type, H5T_CSET_UTF8), "string type");
  return type;
}

void Strings(hid_t group, const std::string& name, const std::vector<std::string>& values) {
  std::vector<const char*> pointers;
  for (const std::string& v : values) pointers.push_back(v.c_str());
  const Handle type = StringType();
  Dataset(group, name, type, pointers);
}

void Attribute(hid_t object, const std::string& name, const std::string& value) {
  const Handle type = StringType();
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "attribute space");
  Handle attribute(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, name);
  const char* text = value.c_str();
  Check(H5Awrite(attribute, type, &text), name);
}

void Attribute(hid_t object, const std::string& name, int64_t value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "attribute space");
  Handle attribute(H5Acreate2(object, name.c_str(), H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, name);
  Check(H5Awrite(attribute, H5T_NATIVE_INT64, &value), name);
}

void Attribute(hid_t object, const std::string& name, const std::vector<std::string>& values) {
  const Handle type = StringType();
  const hsize_t count = values.size();
  Handle space(H5Screate_simple(1, &count, nullptr), H5Sclose, "attribute space");
  Handle attribute(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, name);
  std::vector<const char*> pointers;
  for (const std::string& v : values) pointers.push_back(v.c_str());
  if (!values.empty()) Check(H5Awrite(attribute, type, pointers.data()), name);
}

// A pose column block: tx ty tz qw qx qy qz, NaN where there is none; and its mask.
void Poses(hid_t group, const std::string& name, const std::vector<std::optional<Rigid3d>>& poses) {
  std::vector<double> values;
  std::vector<uint8_t> valid;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& p : poses) {
    valid.push_back(p.has_value());
    if (!p) {
      values.insert(values.end(), 7, nan);
      continue;
    }
    const Eigen::Quaterniond& q = p->rotation;
    values.insert(values.end(), {p->translation.x(), p->translation.y(), p->translation.z(), q.w(), q.x(), q.y(), q.z()});
  }
  Dataset(group, name + "_pose", H5T_NATIVE_DOUBLE, values, 7);
  Dataset(group, name + "_valid", H5T_NATIVE_UINT8, valid);
}

// The input's image of a frame: its file in a recording folder's images/, else "frame N".
std::string ImageRef(const std::string& input, int64_t frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(frame));
  const std::filesystem::path image = std::filesystem::path(input) / "images" / name;
  return std::filesystem::exists(image) ? image.string() : input + "#frame=" + std::to_string(frame);
}

}  // namespace

void WriteHdf5Export(const RunRecords& run, const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become IoErrors, not printed traces
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "file '" + path + "'");
  Handle data = Group(file, "data");
  Attribute(data, "format", "monotag.hdf5/1");
  Attribute(data, "total", static_cast<int64_t>(run.frames.size()));
  Handle demo = Group(data, "demo_0");
  Attribute(demo, "num_samples", static_cast<int64_t>(run.frames.size()));
  Attribute(demo, "source", run.input);
  Attribute(demo, "mode", run.mode);
  Attribute(demo, "maps", run.map_ids);
  Handle obs = Group(demo, "obs");

  std::vector<double> timestamps;
  std::vector<int64_t> frames;
  std::vector<int32_t> maps;
  std::vector<std::string> images;
  std::vector<std::optional<Rigid3d>> cameras;
  for (const FrameView& f : run.frames) {
    timestamps.push_back(f.timestamp_s);
    frames.push_back(f.frame);
    images.push_back(ImageRef(run.input, f.frame));
    cameras.push_back(f.world_from_camera);
    int32_t map = -1;
    for (size_t m = 0; m < run.map_ids.size(); ++m)
      if (f.world_from_camera && run.map_ids[m] == f.map_id) map = static_cast<int32_t>(m);
    maps.push_back(map);
  }
  Dataset(obs, "timestamp_s", H5T_NATIVE_DOUBLE, timestamps);
  Dataset(obs, "frame_index", H5T_NATIVE_INT64, frames);
  Strings(obs, "image_ref", images);
  Poses(obs, "camera", cameras);
  Dataset(obs, "camera_map", H5T_NATIVE_INT32, maps);
  for (const std::string& name : run.wrist_names) {
    std::vector<std::optional<Rigid3d>> in_camera, in_world;
    for (const FrameView& f : run.frames) {
      const auto it = f.wrists.find(name);
      in_camera.push_back(it == f.wrists.end() ? std::nullopt : it->second.camera_from_body);
      in_world.push_back(it == f.wrists.end() ? std::nullopt : it->second.world_from_body);
    }
    Poses(obs, "wrist_" + name + "_camera", in_camera);
    Poses(obs, "wrist_" + name + "_world", in_world);
  }
}

}  // namespace monotag
