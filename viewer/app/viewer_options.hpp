#pragma once
// Command-line options of surfrec-viewer.

#include <optional>
#include <string>

namespace surfrec::viewer {

struct ViewerOptions {
  std::string folder;             // simulation folder to open
  std::string config;             // JSON configuration to load
  std::optional<long long> frame; // frame to select
  std::string screenshot;         // write this PNG once frame's mesh is shown, then exit
  int width = 1280, height = 800;
  bool wireframe = false, flat = false, hide_mesh = false, no_ui = false;
  std::string particles = "hidden";  // hidden, spheres, gaussians
  std::string color_by;              // particle attribute for the colour map
  float opacity = 1.f;
  std::string camera;                // camera state as JSON
  std::string camera_log;            // file receiving one JSON line per camera change
  double timeout_seconds = 600;      // screenshot mode gives up after this
};

// Parses argv; returns an exit code when the program should stop (help, bad options).
std::optional<int> parse_viewer_options(int argc, char** argv, ViewerOptions& options);

}  // namespace surfrec::viewer
