#pragma once
// One map of a saved Atlas (atlas_file.h) for other tools.
//   COLMAP text model (FOLDER/cameras.txt, images.txt, points3D.txt): the camera
//   (PINHOLE, OPENCV, FULL_OPENCV or OPENCV_FISHEYE), every keyframe as an image named by
//   the input frame it was made from ("%06d.png", the name of a recording folder's image)
//   with its camera_from_world and the keypoints that observe a map point, and every point
//   with its track. COLMAP puts the centre of the first pixel at (0.5, 0.5), OpenCV and
//   MonoTag at (0, 0): pixels and the principal point move by half a pixel.
//   PLY (ascii): every map point (grey), and the four corners of each registered anchor
//   (red), in the map's world frame.

#include <string>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"

namespace monotag {

void WriteColmapModel(const Map& map, const Camera& camera, const std::string& folder);
void WriteMapPly(const Map& map, const std::string& path);

}  // namespace monotag
