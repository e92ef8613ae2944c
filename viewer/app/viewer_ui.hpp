#pragma once
// State of the ImGui front end that is not application state: text fields being typed, the
// folder browser, the camera and what was last handed to the renderer.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/application.hpp"
#include "core/folder_model.hpp"
#include "view/camera.hpp"

namespace surfrec::viewer {

class SceneRenderer;

// The ImGui folder browser's state.
struct FolderBrowser {
  bool open = false;
  std::filesystem::path folder;
  DirectoryListing listing;
  std::vector<std::size_t> frame_counts;  // per sub-folder, computed when the listing changes
  void show(const std::filesystem::path& dir);
};

struct ViewerUi {
  explicit ViewerUi(Application& application) : app(application) {}
  Application& app;
  Camera camera;
  bool camera_fitted = false;
  bool show_ui = true;

  // Text fields.
  std::string folder_field, config_field, screenshot_field;
  std::string modules_field;  // cluster modules, comma separated
  FolderBrowser browser;

  // What the renderer holds.
  std::uint64_t shown_result_id = 0;
  std::string shown_color_key;
  std::vector<float> particle_values;
  std::vector<std::string> color_attributes;  // offered in the combo
  bool uploading = false;
  float upload_fraction = 1.f;
  // The sequence mesh the renderer holds (meshes view), and whether the renderer shows the sequence.
  std::shared_ptr<const TriangleMesh> shown_sequence_mesh;
  bool showing_sequence = false;
  float cache_mb = 2048.f;  // the playback panel's memory field

  // The 3D view's rectangle in window coordinates (origin top left): the space between the left and
  // right panels above the status bar, set by draw_panels(); the whole window without the UI.
  float view_left = 0, view_top = 0, view_right = 0, view_bottom = 0;
  // Width over height of that rectangle (the camera fit uses it).
  float view_aspect() const;

  // Requests from the panels, handled by the main loop after drawing.
  bool screenshot_requested = false;
  bool fit_requested = false;

  // Fits the camera to the shown mesh (or the particles when there is no mesh).
  // (In the meshes view: the sequence mesh shown.)
  void fit_camera();
};

// Draws every panel of the window.
void draw_panels(ViewerUi& ui);
// Handles a dropped path: a folder opens, a .json loads, a particle file opens its folder at that frame.
void handle_drop(ViewerUi& ui, const std::filesystem::path& path);

}  // namespace surfrec::viewer
