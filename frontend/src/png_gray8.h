#pragma once
// A fast path for the frames most recordings of a greyscale camera hold: 8-bit greyscale,
// non-interlaced PNG (what `monotag synth` and mono cameras write). libpng's inflate and its
// byte-serial Paeth filter cost 20 ms for a 1920x1080 frame, as much as ORB and markers
// together; libdeflate and a branch-free filter halve that. Every other PNG (colour, 16-bit,
// palette, interlaced, with transparency) is left to OpenCV.

#include <string>

#include "monotag/core/image.h"

namespace monotag {

// Decodes `bytes` (a whole PNG file) into a one-channel image. False when the file is not
// of this kind or is damaged (a chunk's CRC, the zlib stream's Adler-32, sizes): the caller
// then reads it with OpenCV, which reports what is wrong.
bool DecodeGray8Png(const std::string& bytes, Image* image);

}  // namespace monotag
