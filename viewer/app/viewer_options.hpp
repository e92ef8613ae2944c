#pragma once
// Command-line options of surfrec-viewer.

#include <optional>
#include <string>

namespace surfrec::viewer {

struct ViewerOptions {
  std::string folder;             // simulation folder, folder of meshes or mesh file to open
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
  bool meshes = false;               // show the folder's computed meshes instead of reconstructing
  bool play = false;                 // screenshot mode: play from the frame to the end, then write the last
  int passes = 1;                    // times --play plays the sequence
  double fps = 24;                   // playback frame rate
  bool loop = true;                  // playback wraps around (interactive)
  double cache_mb = 2048;            // memory for the meshes of a sequence
  int prefetch = 16;                 // frames loaded ahead of the play head
};

// Parses argv; returns an exit code when the program should stop (help, bad options).
std::optional<int> parse_viewer_options(int argc, char** argv, ViewerOptions& options);

}  // namespace surfrec::viewer
