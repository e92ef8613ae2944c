#include <doctest/doctest.h>

#include <array>
#include <cmath>

#include <glm/glm.hpp>

#include "surfrec/core/error.hpp"
#include "view/camera.hpp"

using surfrec::Vec3f;
using surfrec::viewer::Camera;
using surfrec::viewer::CameraState;

namespace {

// Clip-space → NDC of a world point.
glm::vec3 project(const Camera& camera, float aspect, glm::vec3 world) {
  const glm::vec4 clip = camera.projection_matrix(aspect) * camera.view_matrix() * glm::vec4(world, 1.f);
  return glm::vec3(clip) / clip.w;
}

// Pixel position (x right, y down) of a world point in a viewport.
glm::vec2 to_pixels(const Camera& camera, int width, int height, glm::vec3 world) {
  const glm::vec3 ndc = project(camera, float(width) / float(height), world);
  return {(ndc.x * 0.5f + 0.5f) * float(width), (0.5f - ndc.y * 0.5f) * float(height)};
}

std::array<glm::vec3, 8> corners(Vec3f lo, Vec3f hi) {
  std::array<glm::vec3, 8> c;
  for (int i = 0; i < 8; ++i)
    c[static_cast<std::size_t>(i)] = {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
  return c;
}

void check_box_in_view(const Camera& camera, float aspect, Vec3f lo, Vec3f hi) {
  for (const glm::vec3& corner : corners(lo, hi)) {
    const glm::vec3 ndc = project(camera, aspect, corner);
    CAPTURE(corner.x);
    CAPTURE(corner.y);
    CAPTURE(corner.z);
    CHECK(std::abs(ndc.x) <= 1.f);
    CHECK(std::abs(ndc.y) <= 1.f);
    CHECK(std::abs(ndc.z) <= 1.f);
  }
}

}  // namespace

TEST_CASE("orbit changes yaw and pitch by the stated degrees per pixel") {
  Camera camera;
  const CameraState before = camera.state();
  camera.orbit(10.f, -4.f);
  CHECK(camera.state().yaw_degrees == doctest::Approx(before.yaw_degrees + 10.f * Camera::orbit_degrees_per_pixel));
  CHECK(camera.state().pitch_degrees == doctest::Approx(before.pitch_degrees - 4.f * Camera::orbit_degrees_per_pixel));
  CHECK(camera.state().distance == before.distance);
  CHECK(camera.state().target == before.target);

  camera.key_orbit(-5.f, 2.f);
  CHECK(camera.state().yaw_degrees ==
        doctest::Approx(before.yaw_degrees + 10.f * Camera::orbit_degrees_per_pixel - 5.f));
}

TEST_CASE("yaw wraps around and pitch clamps short of the poles") {
  Camera camera;
  camera.orbit(0.f, 10000.f);
  CHECK(camera.state().pitch_degrees == doctest::Approx(Camera::max_pitch_degrees));
  camera.orbit(0.f, -20000.f);
  CHECK(camera.state().pitch_degrees == doctest::Approx(-Camera::max_pitch_degrees));
  CHECK(camera.state().pitch_degrees > -90.f);

  CameraState s;
  s.yaw_degrees = 190.f;
  camera.set_state(s);
  CHECK(camera.state().yaw_degrees == doctest::Approx(-170.f));
  // The eye is still well defined at the clamped pitch: the view matrix has no NaN.
  s.pitch_degrees = 1000.f;
  camera.set_state(s);
  const glm::mat4 view = camera.view_matrix();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) CHECK(std::isfinite(view[c][r]));
}

TEST_CASE("the eye sits at the stated distance, yaw and pitch from the target") {
  Camera camera;
  CameraState s;
  s.target = {1.f, 2.f, 3.f};
  s.distance = 5.f;
  s.yaw_degrees = 0.f;
  s.pitch_degrees = 0.f;
  camera.set_state(s);
  const glm::vec3 eye = camera.eye();
  CHECK(eye.x == doctest::Approx(1.f));
  CHECK(eye.y == doctest::Approx(2.f));
  CHECK(eye.z == doctest::Approx(8.f));  // yaw 0: on the +Z side
  s.pitch_degrees = 30.f;
  camera.set_state(s);
  CHECK(camera.eye().y == doctest::Approx(2.f + 5.f * std::sin(glm::radians(30.f))));
  CHECK(glm::length(camera.eye() - s.target) == doctest::Approx(5.f));
  // The target is in the centre of the image.
  const glm::vec3 ndc = project(camera, 1.5f, s.target);
  CHECK(ndc.x == doctest::Approx(0.f).epsilon(1e-5));
  CHECK(ndc.y == doctest::Approx(0.f).epsilon(1e-5));
}

TEST_CASE("zoom is multiplicative and never reaches zero") {
  Camera camera;
  camera.fit({-1.f, -1.f, -1.f}, {1.f, 1.f, 1.f});
  const float d0 = camera.state().distance;
  camera.zoom(1.f);
  CHECK(camera.state().distance == doctest::Approx(d0 * Camera::zoom_factor_per_step));
  camera.zoom(2.f);
  CHECK(camera.state().distance == doctest::Approx(d0 * std::pow(Camera::zoom_factor_per_step, 3.f)));
  camera.zoom(-3.f);
  CHECK(camera.state().distance == doctest::Approx(d0));
  for (int i = 0; i < 2000; ++i) camera.zoom(10.f);
  CHECK(camera.state().distance > 0.f);
  CHECK(std::isfinite(camera.projection_matrix(1.f)[0][0]));
  const float closest = camera.state().distance;
  camera.zoom(1.f);
  CHECK(camera.state().distance == closest);  // at the minimum
}

TEST_CASE("pan moves the target in the view plane and the scene follows the cursor") {
  Camera camera;
  CameraState s;
  s.target = {0.5f, -0.25f, 2.f};
  s.distance = 3.f;
  s.yaw_degrees = 40.f;
  s.pitch_degrees = 25.f;
  camera.set_state(s);
  const int width = 800, height = 600;
  const glm::vec3 forward = camera.forward();
  const glm::vec3 old_target = camera.state().target;
  const glm::vec2 before = to_pixels(camera, width, height, old_target);

  camera.pan(40.f, -25.f, height);
  const glm::vec3 moved = camera.state().target - old_target;
  CHECK(glm::length(moved) > 0.f);
  CHECK(glm::dot(moved, forward) == doctest::Approx(0.f).epsilon(1e-6));  // in the view plane
  CHECK(camera.state().yaw_degrees == s.yaw_degrees);
  CHECK(camera.state().distance == s.distance);
  // The old target (a point at the target's depth) moved on screen exactly like the cursor.
  const glm::vec2 after = to_pixels(camera, width, height, old_target);
  CHECK(after.x - before.x == doctest::Approx(40.f).epsilon(1e-3));
  CHECK(after.y - before.y == doctest::Approx(-25.f).epsilon(1e-3));

  const glm::vec3 unchanged = camera.state().target;
  camera.pan(10.f, 10.f, 0);  // no viewport: nothing happens
  CHECK(camera.state().target == unchanged);
}

TEST_CASE("fit puts all eight box corners inside the frustum, from any direction") {
  const Vec3f lo{-2.f, 0.f, 1.f}, hi{3.f, 0.5f, 1.2f};
  for (float yaw : {-150.f, -60.f, 0.f, 30.f, 95.f}) {
    for (float pitch : {-80.f, -10.f, 20.f, 89.f}) {
      Camera camera;
      CameraState s;
      s.yaw_degrees = yaw;
      s.pitch_degrees = pitch;
      camera.set_state(s);
      camera.fit(lo, hi);
      CAPTURE(yaw);
      CAPTURE(pitch);
      check_box_in_view(camera, 1.f, lo, hi);
      check_box_in_view(camera, 16.f / 9.f, lo, hi);
      CHECK(camera.state().yaw_degrees == doctest::Approx(yaw));
    }
  }
  // A tall narrow window needs the aspect-aware fit.
  Camera camera;
  camera.fit(lo, hi, 0.4f);
  check_box_in_view(camera, 0.4f, lo, hi);
  // The fitted box fills the view reasonably (not a dot in the middle).
  Camera snug;
  snug.fit(lo, hi);
  float largest = 0.f;
  for (const glm::vec3& corner : corners(lo, hi)) largest = std::max(largest, std::abs(project(snug, 1.f, corner).x));
  CHECK(largest > 0.4f);
}

TEST_CASE("reset restores the fitted view with the default orientation") {
  Camera camera;
  camera.fit({0.f, 0.f, 0.f}, {10.f, 2.f, 4.f});
  camera.reset();
  const CameraState fitted = camera.state();
  CHECK(fitted.yaw_degrees == CameraState{}.yaw_degrees);
  CHECK(fitted.pitch_degrees == CameraState{}.pitch_degrees);
  CHECK(fitted.target.x == doctest::Approx(5.f));
  check_box_in_view(camera, 1.f, {0.f, 0.f, 0.f}, {10.f, 2.f, 4.f});

  camera.orbit(123.f, 45.f);
  camera.pan(30.f, 60.f, 500);
  camera.zoom(4.f);
  CHECK(camera.state().target != fitted.target);
  camera.reset();
  CHECK(camera.state().target == fitted.target);
  CHECK(camera.state().distance == fitted.distance);
  CHECK(camera.state().yaw_degrees == fitted.yaw_degrees);
  CHECK(camera.state().pitch_degrees == fitted.pitch_degrees);

  Camera unfitted;
  unfitted.zoom(3.f);
  unfitted.reset();
  CHECK(unfitted.state().distance == CameraState{}.distance);
}

TEST_CASE("the near and far planes enclose the fitted box") {
  Camera camera;
  camera.fit({-1.f, -1.f, -1.f}, {1.f, 1.f, 1.f});
  for (int i = 0; i < 5; ++i) {
    camera.zoom(3.f);  // come closer: the eye enters the box eventually
    const glm::vec2 planes = camera.clip_planes();
    CHECK(planes.x > 0.f);
    CHECK(planes.y > planes.x);
    CHECK(project(camera, 1.f, camera.state().target).z < 1.f);
    CHECK(project(camera, 1.f, camera.state().target).z > -1.f);
  }
}

TEST_CASE("camera state JSON round trip") {
  CameraState s;
  s.target = {1.5f, -2.f, 0.25f};
  s.distance = 7.5f;
  s.yaw_degrees = -45.f;
  s.pitch_degrees = 12.5f;
  s.fov_degrees = 60.f;
  const nlohmann::json j = surfrec::viewer::to_json(s);
  CHECK(j.at("target").size() == 3);
  CHECK(j.at("yaw").get<float>() == -45.f);
  const CameraState back = surfrec::viewer::camera_state_from_json(nlohmann::json::parse(j.dump()));
  CHECK(back.target == s.target);
  CHECK(back.distance == s.distance);
  CHECK(back.yaw_degrees == s.yaw_degrees);
  CHECK(back.pitch_degrees == s.pitch_degrees);
  CHECK(back.fov_degrees == s.fov_degrees);
}

TEST_CASE("bad camera JSON throws a ConfigError naming the key") {
  const auto error_pointer = [](const char* text) -> std::string {
    try {
      surfrec::viewer::camera_state_from_json(nlohmann::json::parse(text));
    } catch (const surfrec::ConfigError& e) {
      return e.pointer();
    }
    return "(no error)";
  };
  const char* good_rest = R"("distance": 2, "yaw": 0, "pitch": 0, "fov": 45)";
  CHECK(error_pointer("[1, 2, 3]") == "");
  CHECK(error_pointer(R"({"distance": 2, "yaw": 0, "pitch": 0, "fov": 45})") == "/target");
  CHECK(error_pointer((std::string(R"({"target": [0, 0], )") + good_rest + "}").c_str()) == "/target");
  CHECK(error_pointer((std::string(R"({"target": [0, "a", 0], )") + good_rest + "}").c_str()) == "/target/1");
  CHECK(error_pointer(R"({"target": [0, 0, 0], "distance": -1, "yaw": 0, "pitch": 0, "fov": 45})") == "/distance");
  CHECK(error_pointer(R"({"target": [0, 0, 0], "distance": 1, "yaw": "x", "pitch": 0, "fov": 45})") == "/yaw");
  CHECK(error_pointer(R"({"target": [0, 0, 0], "distance": 1, "yaw": 0, "pitch": 0, "fov": 200})") == "/fov");
  CHECK(error_pointer(R"({"target": [0, 0, 0], "distance": 1, "yaw": 0, "pitch": 0})") == "/fov");
  CHECK(error_pointer((std::string(R"({"target": [0, 0, 0], "zoom": 3, )") + good_rest + "}").c_str()) == "/zoom");
  // Out-of-range pitch is clamped, not an error.
  const CameraState clamped = surfrec::viewer::camera_state_from_json(
      nlohmann::json::parse(R"({"target": [0, 0, 0], "distance": 1, "yaw": 0, "pitch": 120, "fov": 45})"));
  CHECK(clamped.pitch_degrees == doctest::Approx(Camera::max_pitch_degrees));
}
