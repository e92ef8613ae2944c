// surfrec-viewer: GLFW window, input handling and the frame loop around the viewer core.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>

#include "backends/imgui_impl_glfw.h"
#include "backends/imgui_impl_opengl3.h"
#include "imgui.h"
#include "render/scene_renderer.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "view/color_map.hpp"
#include "viewer_options.hpp"
#include "viewer_ui.hpp"

namespace sv = surfrec::viewer;
namespace fs = std::filesystem;

namespace {

// Mouse drag state, fed by the GLFW callbacks.
struct Input {
  sv::ViewerUi* ui = nullptr;
  bool orbiting = false, panning = false;
  double last_x = 0, last_y = 0;
};

Input& input_of(GLFWwindow* window) { return *static_cast<Input*>(glfwGetWindowUserPointer(window)); }

void on_mouse_button(GLFWwindow* window, int button, int action, int mods) {
  Input& in = input_of(window);
  if (action == GLFW_PRESS) {
    if (ImGui::GetIO().WantCaptureMouse) return;
    glfwGetCursorPos(window, &in.last_x, &in.last_y);
    if (button == GLFW_MOUSE_BUTTON_LEFT && !(mods & GLFW_MOD_SHIFT)) in.orbiting = true;
    if (button == GLFW_MOUSE_BUTTON_RIGHT || button == GLFW_MOUSE_BUTTON_MIDDLE ||
        (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_SHIFT)))
      in.panning = true;
  } else if (action == GLFW_RELEASE) {
    in.orbiting = in.panning = false;
  }
}

void on_cursor(GLFWwindow* window, double x, double y) {
  Input& in = input_of(window);
  const float dx = static_cast<float>(x - in.last_x), dy = static_cast<float>(y - in.last_y);
  in.last_x = x;
  in.last_y = y;
  if (in.orbiting) in.ui->camera.orbit(dx, dy);
  if (in.panning) {
    int w = 0, h = 0;
    glfwGetWindowSize(window, &w, &h);
    in.ui->camera.pan(dx, dy, h);
  }
}

void on_scroll(GLFWwindow* window, double /*x*/, double y) {
  if (ImGui::GetIO().WantCaptureMouse) return;
  input_of(window).ui->camera.zoom(static_cast<float>(y));
}

void handle_key(GLFWwindow* window, int key, int action) {
  if (action == GLFW_RELEASE || ImGui::GetIO().WantCaptureKeyboard) return;
  sv::ViewerUi& ui = *input_of(window).ui;
  sv::DisplayOptions& d = ui.app.display();
  const bool press = action == GLFW_PRESS;
  switch (key) {
    case GLFW_KEY_LEFT: ui.camera.key_orbit(-5.f, 0.f); break;
    case GLFW_KEY_RIGHT: ui.camera.key_orbit(5.f, 0.f); break;
    case GLFW_KEY_UP: ui.camera.key_orbit(0.f, 5.f); break;
    case GLFW_KEY_DOWN: ui.camera.key_orbit(0.f, -5.f); break;
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD: ui.camera.zoom(1.f); break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT: ui.camera.zoom(-1.f); break;
    case GLFW_KEY_PAGE_UP: ui.app.step_frame(-1); break;
    case GLFW_KEY_PAGE_DOWN: ui.app.step_frame(1); break;
    default: break;
  }
  if (!press) return;  // the toggles do not auto-repeat
  switch (key) {
    case GLFW_KEY_W: d.wireframe = !d.wireframe; break;
    case GLFW_KEY_F: d.flat_shading = !d.flat_shading; break;
    case GLFW_KEY_M: d.show_mesh = !d.show_mesh; break;
    case GLFW_KEY_R: ui.camera.reset(); break;
    case GLFW_KEY_P: d.particles = static_cast<sv::ParticleMode>((static_cast<int>(d.particles) + 1) % 3); break;
    case GLFW_KEY_SPACE:  // plays or pauses the meshes, or reconstructs
      if (ui.app.view_source() == sv::ViewSource::meshes) ui.app.player().playback().toggle();
      else ui.app.rerun();
      break;
    case GLFW_KEY_ESCAPE: ui.app.cancel(); break;
    case GLFW_KEY_H: ui.show_ui = !ui.show_ui; break;
    default: break;
  }
}

void on_key(GLFWwindow* window, int key, int /*scancode*/, int action, int /*mods*/) {
  try {  // nothing may propagate through GLFW's C code
    handle_key(window, key, action);
  } catch (const std::exception& e) {
    input_of(window).ui->app.post(sv::Message::Level::error, e.what());
  }
}

void on_drop(GLFWwindow* window, int count, const char** paths) {
  if (count <= 0) return;
  sv::ViewerUi& ui = *input_of(window).ui;
  try {  // nothing may propagate through GLFW's C code
    sv::handle_drop(ui, fs::u8path(paths[0]));
  } catch (const std::exception& e) {
    ui.app.post(sv::Message::Level::error, std::string("cannot open the dropped path: ") + e.what());
  }
}

void on_glfw_error(int code, const char* text) { std::fprintf(stderr, "surfrec-viewer: GLFW error %d: %s\n", code, text); }

// Hands the sequence mesh at the play head to the renderer: a frame without a mesh clears the view;
// while the next one loads, the previous one stays.
void sync_sequence(sv::ViewerUi& ui, sv::SceneRenderer& renderer) {
  if (!ui.showing_sequence) {
    renderer.set_mesh(nullptr);
    renderer.set_particles(nullptr, {});
    ui.shown_color_key.clear();
    ui.color_attributes.clear();
    ui.particle_values.clear();
    ui.showing_sequence = true;
  }
  const auto mesh = ui.app.player().mesh();
  const auto status = ui.app.player().state().status;
  const bool nothing_to_show = status == sv::FrameStatus::not_computed || status == sv::FrameStatus::failed;
  if (mesh ? mesh == ui.shown_sequence_mesh : !nothing_to_show || !ui.shown_sequence_mesh) return;
  renderer.set_mesh(mesh);
  ui.shown_sequence_mesh = mesh;
  if (mesh && !ui.camera_fitted) ui.fit_camera();
}

// Hands a new result and the colour attribute to the renderer.
void sync_renderer(sv::ViewerUi& ui, sv::SceneRenderer& renderer) {
  if (ui.app.view_source() == sv::ViewSource::meshes) {
    sync_sequence(ui, renderer);
    return;
  }
  if (ui.showing_sequence) {  // back from the meshes view: show the reconstruction again
    ui.showing_sequence = false;
    ui.shown_sequence_mesh.reset();
    ui.shown_result_id = 0;
    ui.shown_color_key.clear();
    renderer.set_mesh(nullptr);
  }
  const auto r = ui.app.current();
  if (!r) return;
  sv::DisplayOptions& d = ui.app.display();
  const bool new_result = r->id != ui.shown_result_id;
  if (new_result) {
    renderer.set_mesh(r->mesh);
    ui.color_attributes.clear();
    if (r->particles) ui.color_attributes = sv::colorable_attributes(*r->particles);
    if (!r->densities.empty()) ui.color_attributes.push_back("density (SPH)");
  }
  const std::string key = std::to_string(r->id) + "/" + d.color_attribute;
  if (key != ui.shown_color_key) {
    ui.particle_values.clear();
    if (r->particles) {
      if (d.color_attribute == "density (SPH)" && r->densities.size() == r->particles->size()) {
        ui.particle_values = r->densities;
      } else {
        try {
          ui.particle_values = sv::particle_scalar(*r->particles, d.color_attribute);
        } catch (const std::exception&) {
          if (!ui.color_attributes.empty() && d.color_attribute != ui.color_attributes.front()) {
            d.color_attribute = ui.color_attributes.front();
            ui.particle_values = sv::particle_scalar(*r->particles, d.color_attribute);
          }
        }
      }
    }
    renderer.set_particles(r->particles, ui.particle_values);
    ui.shown_color_key = key;
  }
  if (d.auto_range && !ui.particle_values.empty()) {
    const auto [lo, hi] = sv::finite_range(ui.particle_values);
    d.range_min = lo;
    d.range_max = hi;
  }
  if (new_result) {
    ui.shown_result_id = r->id;
    if (!ui.camera_fitted) ui.fit_camera();
  }
}

class CameraLog {
 public:
  explicit CameraLog(const std::string& path) {
    if (!path.empty()) out_.open(path, std::ios::app);
  }
  bool ok() const { return out_.is_open() && out_.good(); }
  void record(const sv::ViewerUi& ui) {
    if (!out_.is_open()) return;
    nlohmann::json j = sv::to_json(ui.camera.state());
    const auto& d = ui.app.display();
    j["wireframe"] = d.wireframe;
    j["flat"] = d.flat_shading;
    j["particles"] = static_cast<int>(d.particles);
    j["show_mesh"] = d.show_mesh;
    const std::string line = j.dump();
    if (line == last_) return;
    last_ = line;
    out_ << line << std::endl;
  }

 private:
  std::ofstream out_;
  std::string last_;
};

// How the screenshot mode's --play goes, pass by pass.
struct PlayStats {
  bool in_pass = false;
  int passes_done = 0;
  std::size_t first = 0;  // the frame every pass starts from
  std::chrono::steady_clock::time_point pass_start;
  std::chrono::steady_clock::time_point last_change;  // when the head last moved in the pass
  std::size_t last_position = 0;
  std::uint64_t played_before = 0, stalls_before = 0;
  int ui_frames = 0;  // UI frames drawn in the pass
};

void start_pass(sv::SequencePlayer& player, PlayStats& play, std::chrono::steady_clock::time_point now) {
  if (play.passes_done == 0) play.first = player.position();
  else player.seek(play.first);
  play.in_pass = true;
  play.pass_start = play.last_change = now;
  play.last_position = player.position();
  play.played_before = player.playback().frames_played();
  play.stalls_before = player.playback().stalls();
  play.ui_frames = 0;
  player.playback().play();
}

void report_pass(const sv::SequencePlayer& player, PlayStats& play) {
  const sv::Playback& playback = player.playback();
  // N frame changes at the rate r take N / r seconds: timed to the last change, not to the pause after it.
  const double seconds = std::chrono::duration<double>(play.last_change - play.pass_start).count();
  const auto frames = playback.frames_played() - play.played_before;
  const auto counters = player.cache().counters();
  ++play.passes_done;
  play.in_pass = false;
  std::printf("playback    %llu frames in %.2f s: %.1f frames/s (asked %.1f), %d UI frames, %llu waits for a mesh; "
              "pass %d; cache %zu read (%.0f ms each), %zu evicted, %.0f MB held\n",
              static_cast<unsigned long long>(frames), seconds, seconds > 0 ? static_cast<double>(frames) / seconds : 0.0,
              playback.fps(), play.ui_frames, static_cast<unsigned long long>(playback.stalls() - play.stalls_before),
              play.passes_done, counters.loads,
              counters.loads + counters.failures ? 1000 * counters.read_seconds / double(counters.loads + counters.failures) : 0.0,
              counters.evictions,
              static_cast<double>(player.cache().bytes_cached()) / (1024.0 * 1024.0));
  std::fflush(stdout);
}

// One UI frame of the screenshot mode in the meshes view: waits until the frame at the play head is
// drawn (then plays to the end with --play, --passes times) and writes the PNG. Returns the exit code
// once done, else -1.
int sequence_screenshot_step(const sv::ViewerOptions& o, sv::Application& app, sv::ViewerUi& ui, int fb_width,
                             int fb_height, int& ready_frames, PlayStats& play,
                             std::chrono::steady_clock::time_point start) {
  sv::SequencePlayer& player = app.player();
  const sv::FrameState state = player.state();
  const sv::MeshFrame* frame = player.frame();
  const std::string name = frame ? "frame " + std::to_string(frame->number) : "the frame";
  if (state.status == sv::FrameStatus::not_computed) {
    std::fprintf(stderr, "surfrec-viewer: error: %s has no mesh %s; compute it with surfrec batch or in the viewer\n",
                 name.c_str(), frame ? surfrec::io::display(frame->mesh).c_str() : "");
    return 2;
  }
  if (state.status == sv::FrameStatus::failed) {
    std::fprintf(stderr, "surfrec-viewer: error: %s: %s\n", name.c_str(), state.error.c_str());
    return 2;
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - start > std::chrono::duration<double>(o.timeout_seconds)) {
    std::fprintf(stderr, "surfrec-viewer: error: timed out after %.0f s waiting for the mesh of %s\n", o.timeout_seconds,
                 name.c_str());
    return 3;
  }
  if (play.in_pass) {
    if (player.position() != play.last_position) {
      play.last_position = player.position();
      play.last_change = now;
    }
    if (player.playback().playing()) {
      ++play.ui_frames;
      return -1;
    }
    report_pass(player, play);
  }
  const bool shown = state.status == sv::FrameStatus::ready && ui.shown_sequence_mesh == player.mesh() && !ui.uploading;
  if (o.play && shown && play.passes_done < o.passes) {
    start_pass(player, play, now);
    return -1;
  }
  ready_frames = shown ? ready_frames + 1 : 0;
  if (ready_frames < 3) return -1;  // a couple of complete frames, then this one is written
  try {
    sv::write_framebuffer_png(o.screenshot, fb_width, fb_height);
    std::printf("screenshot  %s (%dx%d), %s, %zu triangles\n", o.screenshot.c_str(), fb_width, fb_height, name.c_str(),
                player.mesh()->triangle_count());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "surfrec-viewer: error: %s\n", e.what());
    return 2;
  }
}

// The GL_RENDERER string of the current context (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)" for software GL).
std::string gl_renderer_name() {
  using GetString = const unsigned char* (*)(unsigned int);
  constexpr unsigned int gl_renderer = 0x1F01;
  const auto get_string = reinterpret_cast<GetString>(glfwGetProcAddress("glGetString"));
  const unsigned char* name = get_string ? get_string(gl_renderer) : nullptr;
  return name ? reinterpret_cast<const char*>(name) : "unknown";
}

fs::path default_surfrec_binary() {
  const fs::path self = surfrec::platform::executable_path();
  std::error_code ec;
  for (const char* name : {"surfrec", "surfrec.exe"}) {
    const fs::path sibling = self.parent_path() / name;
    if (!self.empty() && fs::exists(sibling, ec)) return sibling;
  }
#ifdef SURFREC_CLI_PATH
  if (fs::exists(SURFREC_CLI_PATH, ec)) return SURFREC_CLI_PATH;
#endif
  return "surfrec";
}

// The newest error message, printed for the screenshot mode's exit.
int fail_with_last_error(const sv::Application& app) {
  std::string text = "cannot open the input";
  for (const auto& m : app.messages())
    if (m.level == sv::Message::Level::error) text = m.text;
  std::fprintf(stderr, "surfrec-viewer: error: %s\n", text.c_str());
  return 2;
}

// --frame: the frame number in the simulation folder, or in the meshes opened without one.
bool select_start_frame(sv::Application& app, long long number) {
  if (!app.meshes_only()) return app.select_frame(number);
  const auto& frames = app.player().sequence().frames;
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].number == number) {
      app.player().seek(i);
      return true;
    }
  std::vector<surfrec::io::FrameFile> listed;
  for (const auto& f : frames) listed.push_back({f.number, f.mesh});
  app.post(sv::Message::Level::error, "frame " + std::to_string(number) + " is not among the " +
                                          app.player().sequence().description + " (frames " +
                                          surfrec::io::describe_frame_numbers(listed) + ")");
  return false;
}

int run(const sv::ViewerOptions& o) {
  const bool screenshot_mode = !o.screenshot.empty();
  sv::Application app;
  app.player().cache().set_byte_limit(static_cast<std::uint64_t>(o.cache_mb * 1024 * 1024));
  app.player().cache().set_prefetch(static_cast<std::size_t>(o.prefetch));
  sv::ViewerUi ui(app);
  ui.show_ui = !o.no_ui;
  ui.cache_mb = static_cast<float>(o.cache_mb);
  app.player().playback().set_fps(o.fps);
  app.player().playback().set_loop(o.loop && !o.play);
  app.surfrec_executable = default_surfrec_binary();
  sv::DisplayOptions& d = app.display();
  d.wireframe = o.wireframe;
  d.flat_shading = o.flat;
  d.show_mesh = !o.hide_mesh;
  d.opacity = o.opacity;
  d.particles = o.particles == "spheres" ? sv::ParticleMode::spheres
                : o.particles == "gaussians" ? sv::ParticleMode::gaussians
                                             : sv::ParticleMode::hidden;
  if (!o.color_by.empty()) d.color_attribute = o.color_by;

  if (!o.config.empty()) {
    ui.config_field = o.config;
    if (!app.load_config(o.config) && screenshot_mode) {
      std::fprintf(stderr, "surfrec-viewer: error: %s\n", app.config().error().c_str());
      return 2;
    }
  } else {
    ui.config_field = "surfrec_viewer_config.json";
  }
  if (!o.folder.empty()) {
    ui.folder_field = o.folder;
    if (!app.open_path(o.folder) && screenshot_mode) return fail_with_last_error(app);
    ui.browser.folder = app.folder().is_open() ? app.folder().folder() : fs::path(o.folder);
    if (o.meshes) app.show_computed_meshes(true);
  } else if (screenshot_mode) {
    std::fprintf(stderr, "surfrec-viewer: error: --screenshot needs a simulation folder or a mesh\n");
    return 2;
  }
  if (o.frame && !select_start_frame(app, *o.frame) && screenshot_mode) return fail_with_last_error(app);
  const bool playing_meshes = app.view_source() == sv::ViewSource::meshes;
  if (screenshot_mode && !playing_meshes) app.rerun();  // no debounce: start at once
  if (o.play && !playing_meshes) {
    std::fprintf(stderr, "surfrec-viewer: error: --play plays meshes: add --meshes, or open a folder of meshes\n");
    return 2;
  }
  ui.screenshot_field = screenshot_mode ? o.screenshot : "surfrec_viewer_screenshot.png";
  std::optional<sv::CameraState> initial_camera;
  if (!o.camera.empty()) {
    try {
      initial_camera = sv::camera_state_from_json(nlohmann::json::parse(o.camera));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "surfrec-viewer: error: --camera: %s\n", e.what());
      return 2;
    }
  }

  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) {
    std::fprintf(stderr, "surfrec-viewer: error: cannot initialise GLFW (no display?)\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(o.width, o.height, "surfrec-viewer", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "surfrec-viewer: error: cannot create an OpenGL 3.3 core window\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(screenshot_mode ? 0 : 1);
  if (o.play) std::printf("renderer    %s\n", gl_renderer_name().c_str());  // the rates depend on it

  Input input;
  input.ui = &ui;
  glfwSetWindowUserPointer(window, &input);
  // Our callbacks first: the ImGui backend installed afterwards calls them before its own.
  glfwSetMouseButtonCallback(window, on_mouse_button);
  glfwSetCursorPosCallback(window, on_cursor);
  glfwSetScrollCallback(window, on_scroll);
  glfwSetKeyCallback(window, on_key);
  glfwSetDropCallback(window, on_drop);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  int exit_code = 0;
  {
    std::optional<sv::SceneRenderer> renderer;
    try {
      renderer.emplace();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "surfrec-viewer: error: %s\n", e.what());
      exit_code = 1;
    }
    CameraLog camera_log(o.camera_log);
    if (!o.camera_log.empty() && !camera_log.ok()) app.post(sv::Message::Level::error, "cannot write the camera log " + o.camera_log);
    const auto start = std::chrono::steady_clock::now();
    int ready_frames = 0;
    PlayStats play;
    bool camera_applied = false;
    // Screenshot mode reports how the UI frames went while the mesh was uploaded.
    int upload_frames = 0;
    double longest_upload_frame = 0;
    auto frame_start = std::chrono::steady_clock::now();
    while (renderer && !glfwWindowShouldClose(window)) {
      const auto now = std::chrono::steady_clock::now();
      if (ui.uploading) {
        ++upload_frames;
        longest_upload_frame = std::max(longest_upload_frame, std::chrono::duration<double>(now - frame_start).count());
      }
      frame_start = now;
      if (screenshot_mode) glfwPollEvents();
      else glfwWaitEventsTimeout(1.0 / 30.0);
      try {
        app.update();
        sync_renderer(ui, *renderer);
      } catch (const std::exception& e) {  // never end the session over one bad result
        app.post(sv::Message::Level::error, e.what());
        if (const auto r = app.current()) {  // do not retry the same result every frame
          ui.shown_result_id = r->id;
          ui.shown_color_key = std::to_string(r->id) + "/" + app.display().color_attribute;
        }
      }
      if (initial_camera && ui.camera_fitted && !camera_applied) {
        ui.camera.set_state(*initial_camera);
        camera_applied = true;
      }
      // A sequence mesh goes up whole, so that every frame of the playback is complete.
      ui.uploading = !(app.view_source() == sv::ViewSource::meshes ? renderer->upload_step(std::numeric_limits<std::size_t>::max())
                                      : renderer->upload_step());
      ui.upload_fraction = renderer->upload_fraction();

      int fb_width = 0, fb_height = 0;
      glfwGetFramebufferSize(window, &fb_width, &fb_height);
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      {
        const ImVec2 size = ImGui::GetIO().DisplaySize;
        ui.view_left = 0, ui.view_top = 0, ui.view_right = size.x, ui.view_bottom = size.y;
      }
      if (ui.show_ui) sv::draw_panels(ui);
      ImGui::Render();
      if (ui.fit_requested) {  // after the layout, so the fit knows the view's shape
        ui.fit_requested = false;
        ui.fit_camera();
      }

      sv::MeshStyle mesh_style;
      mesh_style.visible = d.show_mesh;
      mesh_style.wireframe = d.wireframe;
      mesh_style.flat_shading = d.flat_shading;
      mesh_style.opacity = d.opacity;
      sv::ParticleDisplay particles;
      particles.style = d.particles == sv::ParticleMode::spheres     ? sv::ParticleStyle::spheres
                        : d.particles == sv::ParticleMode::gaussians ? sv::ParticleStyle::gaussians
                                                                     : sv::ParticleStyle::hidden;
      const auto radius = app.config().get("particle_radius");
      particles.radius = radius.is_number() ? radius.get<float>() * d.particle_scale : 0.f;
      particles.color_map = d.color_map;
      particles.range_min = d.range_min;
      particles.range_max = d.range_max > d.range_min ? d.range_max : d.range_min + 1e-6f;
      // The view rectangle from window coordinates (top left origin) to framebuffer pixels (bottom left).
      const ImVec2 window_size = ImGui::GetIO().DisplaySize;
      const float sx = window_size.x > 0 ? static_cast<float>(fb_width) / window_size.x : 1.f;
      const float sy = window_size.y > 0 ? static_cast<float>(fb_height) / window_size.y : 1.f;
      sv::Viewport view;
      view.x = static_cast<int>(ui.view_left * sx);
      view.width = static_cast<int>(ui.view_right * sx) - view.x;
      view.y = fb_height - static_cast<int>(ui.view_bottom * sy);
      view.height = static_cast<int>(ui.view_bottom * sy) - static_cast<int>(ui.view_top * sy);
      renderer->render(ui.camera, mesh_style, particles, fb_width, fb_height, view, glm::vec3(0.12f, 0.12f, 0.14f));
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      camera_log.record(ui);

      if (ui.screenshot_requested) {
        ui.screenshot_requested = false;
        try {
          sv::write_framebuffer_png(ui.screenshot_field, fb_width, fb_height);
          app.post(sv::Message::Level::info, "screenshot written to " + ui.screenshot_field);
        } catch (const std::exception& e) {
          app.post(sv::Message::Level::error, e.what());
        }
      }

      if (screenshot_mode && playing_meshes) {
        const int code = sequence_screenshot_step(o, app, ui, fb_width, fb_height, ready_frames, play, start);
        if (code >= 0) {
          exit_code = code;
          break;
        }
      } else if (screenshot_mode) {
        const auto last = app.last_finished();
        const bool idle = app.job().state() == sv::ReconstructionJob::State::idle;
        if (idle && last && last->status != sv::ReconstructionResult::Status::done) {
          std::fprintf(stderr, "surfrec-viewer: error: %s\n", last->error.c_str());
          exit_code = 2;
          break;
        }
        const bool shown = idle && app.current() && app.current()->id == ui.shown_result_id && !ui.uploading;
        ready_frames = shown ? ready_frames + 1 : 0;
        if (ready_frames >= 3) {  // a couple of complete frames, then this one is written
          try {
            sv::write_framebuffer_png(o.screenshot, fb_width, fb_height);
            std::printf("screenshot  %s (%dx%d)\n", o.screenshot.c_str(), fb_width, fb_height);
            if (const auto r = app.current(); r && r->mesh)
              std::printf("upload      %zu triangles in %d UI frames, longest frame %.0f ms\n", r->mesh->triangle_count(),
                          upload_frames, 1000 * longest_upload_frame);
          } catch (const std::exception& e) {
            std::fprintf(stderr, "surfrec-viewer: error: %s\n", e.what());
            exit_code = 2;
          }
          break;
        }
        if (std::chrono::steady_clock::now() - start > std::chrono::duration<double>(o.timeout_seconds)) {
          std::fprintf(stderr, "surfrec-viewer: error: timed out after %.0f s waiting for the reconstruction\n",
                       o.timeout_seconds);
          exit_code = 3;
          break;
        }
      }
      glfwSwapBuffers(window);
    }
    app.cancel();
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  // The viewer reconstructs frame after frame: huge-page malloc as in the CLI (see platform.hpp).
  surfrec::platform::restart_with_tuned_allocator(argv);
  sv::ViewerOptions options;
  if (const auto code = sv::parse_viewer_options(argc, argv, options)) return *code;
  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "surfrec-viewer: error: %s\n", e.what());
    return 1;
  }
}
