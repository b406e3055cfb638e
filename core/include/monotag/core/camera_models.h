#pragma once
// Camera projection models, templated on the scalar so Ceres can differentiate through them.
// Parameter layouts (the order used in calibration files and Ceres parameter blocks):
//   pinhole : fx fy cx cy
//   radtan  : fx fy cx cy k1 k2 p1 p2 k3        (OpenCV's 5-term model)
//   fisheye : fx fy cx cy k1 k2 k3 k4           (Kannala-Brandt equidistant, cv::fisheye)
// Pixel convention: OpenCV's, the centre of pixel (0,0) is at (0.0, 0.0).
//
// Project() returns false when the point is outside the model's valid domain (behind the
// camera, or beyond the radius where the distortion polynomial stops being monotonic); the
// runtime Camera turns that into an explicit "not projectable" result, never NaN.

#include <cmath>

namespace monotag {

enum class CameraModelType { kPinhole, kRadTan, kFisheye };

struct PinholeModel {
  static constexpr int kNumParams = 4;
  static constexpr const char* kName = "pinhole";

  template <typename T>
  static bool Project(const T* params, const T* point, T* pixel) {
    if (!(point[2] > T(0.0))) return false;
    const T x = point[0] / point[2];
    const T y = point[1] / point[2];
    pixel[0] = params[0] * x + params[2];
    pixel[1] = params[1] * y + params[3];
    return true;
  }
};

struct RadTanModel {
  static constexpr int kNumParams = 9;
  static constexpr const char* kName = "radtan";

  // Normalised undistorted (x, y) -> normalised distorted coordinates.
  template <typename T>
  static void Distort(const T* params, const T& x, const T& y, T* xd, T* yd) {
    const T& k1 = params[4];
    const T& k2 = params[5];
    const T& p1 = params[6];
    const T& p2 = params[7];
    const T& k3 = params[8];
    const T r2 = x * x + y * y;
    const T radial = T(1.0) + r2 * (k1 + r2 * (k2 + r2 * k3));
    *xd = x * radial + T(2.0) * p1 * x * y + p2 * (r2 + T(2.0) * x * x);
    *yd = y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * x * y;
  }

  // `max_radius2` is the squared normalised radius of the valid domain (Camera computes it).
  template <typename T>
  static bool Project(const T* params, const T* point, T* pixel, double max_radius2 = 1e12) {
    if (!(point[2] > T(0.0))) return false;
    const T x = point[0] / point[2];
    const T y = point[1] / point[2];
    if (!(x * x + y * y <= T(max_radius2))) return false;
    T xd, yd;
    Distort(params, x, y, &xd, &yd);
    pixel[0] = params[0] * xd + params[2];
    pixel[1] = params[1] * yd + params[3];
    return true;
  }
};

struct FisheyeModel {
  static constexpr int kNumParams = 8;
  static constexpr const char* kName = "fisheye";

  template <typename T>
  static T DistortAngle(const T* params, const T& theta) {
    const T t2 = theta * theta;
    return theta * (T(1.0) + t2 * (params[4] + t2 * (params[5] + t2 * (params[6] + t2 * params[7]))));
  }

  // `max_theta` bounds the incidence angle (radians) of the valid domain.
  template <typename T>
  static bool Project(const T* params, const T* point, T* pixel, double max_theta = 3.0) {
    using std::atan2;
    using std::sqrt;
    const T r2 = point[0] * point[0] + point[1] * point[1];
    T xd, yd;
    if (r2 < T(1e-24)) {
      // On the optical axis theta_d / r -> 1 / z; the direct form keeps Jacobians finite.
      if (!(point[2] > T(0.0))) return false;
      xd = point[0] / point[2];
      yd = point[1] / point[2];
    } else {
      const T r = sqrt(r2);
      const T theta = atan2(r, point[2]);
      if (!(theta <= T(max_theta))) return false;
      const T factor = DistortAngle(params, theta) / r;
      xd = point[0] * factor;
      yd = point[1] * factor;
    }
    pixel[0] = params[0] * xd + params[2];
    pixel[1] = params[1] * yd + params[3];
    return true;
  }
};

}  // namespace monotag
