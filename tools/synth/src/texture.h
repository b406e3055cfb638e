#pragma once
// Procedural albedo textures, rasterised once per surface and sampled bilinearly.

#include <vector>

#include "monotag/synth/scene.h"

namespace monotag::synth {

class Texture {
 public:
  // A texture covering width_m x height_m (at most 4096 texels a side: coarser if larger).
  Texture(const TextureSpec& spec, double width_m, double height_m, uint32_t seed_salt);

  // Albedo at surface coordinates measured from the surface's (-w/2, -h/2) corner.
  float Sample(double x_m, double y_m) const {
    const double fx = x_m / texel_m_ - 0.5;
    const double fy = y_m / texel_m_ - 0.5;
    int x0 = static_cast<int>(std::floor(fx));
    int y0 = static_cast<int>(std::floor(fy));
    const float ax = static_cast<float>(fx - x0);
    const float ay = static_cast<float>(fy - y0);
    const int x1 = Clamp(x0 + 1, width_), y1 = Clamp(y0 + 1, height_);
    x0 = Clamp(x0, width_);
    y0 = Clamp(y0, height_);
    const float top = At(x0, y0) * (1 - ax) + At(x1, y0) * ax;
    const float bottom = At(x0, y1) * (1 - ax) + At(x1, y1) * ax;
    return top * (1 - ay) + bottom * ay;
  }

 private:
  static int Clamp(int v, int size) { return v < 0 ? 0 : (v >= size ? size - 1 : v); }
  float At(int x, int y) const { return albedo_[static_cast<size_t>(y) * width_ + x]; }

  int width_ = 1;
  int height_ = 1;
  double texel_m_ = 0.002;
  std::vector<float> albedo_;
};

}  // namespace monotag::synth
