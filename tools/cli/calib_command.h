#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag calib camera IMAGES...`: a camera calibration from board photos.
void AddCalibCommand(CLI::App* app);

}  // namespace monotag::cli
