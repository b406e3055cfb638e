#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag export OUT --format F --out FOLDER`: a finished run's trajectories (tum, euroc,
// kitti), its maps from the saved Atlas (colmap, ply) or an HDF5 training file (hdf5).
void AddExportCommand(CLI::App* app);

}  // namespace monotag::cli
