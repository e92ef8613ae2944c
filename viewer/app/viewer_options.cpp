#include "viewer_options.hpp"

#include <CLI/CLI.hpp>

namespace surfrec::viewer {

std::optional<int> parse_viewer_options(int argc, char** argv, ViewerOptions& o) {
  CLI::App app{"surfrec-viewer: reconstruct and inspect SPH fluid surfaces interactively"};
  app.set_version_flag("--version", "surfrec-viewer 0.1.0");
  app.add_option("folder", o.folder, "simulation folder, folder of meshes or mesh file to open");
  app.add_option("--config,-c", o.config, "JSON configuration to load (the same files as surfrec frame)");
  app.add_option("--frame,-n", o.frame, "frame number to show");
  app.add_option("--screenshot", o.screenshot,
                 "write a PNG of the window once the frame's mesh is shown, then exit (non-zero on failure)");
  std::string size;
  app.add_option("--size", size, "window size WxH (default 1280x800)");
  app.add_flag("--wireframe", o.wireframe, "draw the mesh as wireframe");
  app.add_flag("--flat", o.flat, "flat shading instead of smooth (Phong) shading");
  app.add_option("--particles", o.particles, "draw particles: hidden, spheres or gaussians")
      ->check(CLI::IsMember({"hidden", "spheres", "gaussians"}));
  app.add_option("--color-by", o.color_by, "particle attribute for the colour map (default: velocity)");
  app.add_option("--opacity", o.opacity, "mesh opacity in (0, 1]")->check(CLI::Range(0.01, 1.0));
  app.add_flag("--hide-mesh", o.hide_mesh, "do not draw the mesh");
  app.add_flag("--no-ui", o.no_ui, "hide the panels (3D view only)");
  app.add_option("--camera", o.camera,
                 R"(camera as JSON, e.g. {"target":[0,0,0],"distance":2,"yaw":30,"pitch":20,"fov":45})");
  app.add_option("--camera-log", o.camera_log, "append the camera state as one JSON line per change to FILE");
  app.add_option("--timeout", o.timeout_seconds, "seconds the screenshot mode waits for the mesh (default 600)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--meshes", o.meshes,
               "show the meshes computed for the configuration (the sequence player) instead of reconstructing");
  app.add_flag("--play", o.play,
               "with --screenshot: play the mesh sequence from --frame to the last frame once, print the playback "
               "rate, and write the last frame");
  app.add_option("--passes", o.passes, "with --play: play the sequence this many times, each from --frame (default 1)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--fps", o.fps, "playback frame rate (default 24)")->check(CLI::Range(0.1, 1000.0));
  app.add_flag("!--no-loop", o.loop, "stop at the last frame instead of wrapping around");
  app.add_option("--cache-mb", o.cache_mb, "memory for the meshes of a sequence in MB (default 2048)")
      ->check(CLI::Range(1.0, 1048576.0));
  app.add_option("--prefetch", o.prefetch, "frames loaded ahead of the play head (default 16)")
      ->check(CLI::Range(0, 100000));
  try {
    app.parse(argc, argv);
    if (!size.empty()) {
      const auto x = size.find('x');
      if (x == std::string::npos) throw CLI::ValidationError("--size", "expected WxH, e.g. 1280x800");
      try {
        o.width = std::stoi(size.substr(0, x));
        o.height = std::stoi(size.substr(x + 1));
      } catch (const std::exception&) {
        throw CLI::ValidationError("--size", "expected WxH, e.g. 1280x800, got " + size);
      }
      if (o.width < 64 || o.height < 64 || o.width > 8192 || o.height > 8192)
        throw CLI::ValidationError("--size", "width and height must be in [64, 8192], got " + size);
    }
    if (o.play && o.screenshot.empty()) throw CLI::ValidationError("--play", "needs --screenshot");
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return std::nullopt;
}

}  // namespace surfrec::viewer
