#include "camera.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "surfrec/core/error.hpp"

namespace surfrec::viewer {
namespace {

glm::vec3 to_glm(const surfrec::Vec3f& v) {
  return {v.x, v.y, v.z};
}

float wrap_degrees(float degrees) {
  float wrapped = std::fmod(degrees + 180.f, 360.f);
  if (wrapped < 0.f) wrapped += 360.f;
  return wrapped - 180.f;
}

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Smallest distance allowed, relative to the scene size, and absolutely.
constexpr float kMinDistanceFraction = 1e-4f;
constexpr float kMinDistanceAbsolute = 1e-6f;
// Largest distance allowed, relative to the scene size.
constexpr float kMaxDistanceFactor = 1e4f;
// Extra room around the bounding sphere after fit().
constexpr float kFitMargin = 1.05f;

}  // namespace

Camera::Camera() : fitted_state_(state_) {}

float Camera::minimum_distance() const {
  return has_fit_ ? std::max(kMinDistanceAbsolute, kMinDistanceFraction * fit_radius_) : kMinDistanceAbsolute;
}

float Camera::maximum_distance() const {
  return has_fit_ ? std::max(1.f, kMaxDistanceFactor * fit_radius_) : 1e30f;
}

void Camera::set_state(const CameraState& s) {
  CameraState next = state_;
  if (finite(s.target)) next.target = s.target;
  if (std::isfinite(s.distance)) next.distance = s.distance;
  if (std::isfinite(s.yaw_degrees)) next.yaw_degrees = s.yaw_degrees;
  if (std::isfinite(s.pitch_degrees)) next.pitch_degrees = s.pitch_degrees;
  if (std::isfinite(s.fov_degrees)) next.fov_degrees = s.fov_degrees;
  next.distance = std::clamp(next.distance, minimum_distance(), maximum_distance());
  next.yaw_degrees = wrap_degrees(next.yaw_degrees);
  next.pitch_degrees = std::clamp(next.pitch_degrees, -max_pitch_degrees, max_pitch_degrees);
  next.fov_degrees = std::clamp(next.fov_degrees, min_fov_degrees, max_fov_degrees);
  state_ = next;
}

void Camera::orbit(float dx_pixels, float dy_pixels) {
  key_orbit(dx_pixels * orbit_degrees_per_pixel, dy_pixels * orbit_degrees_per_pixel);
}

void Camera::key_orbit(float yaw_degrees, float pitch_degrees) {
  CameraState s = state_;
  s.yaw_degrees += yaw_degrees;
  s.pitch_degrees += pitch_degrees;
  set_state(s);
}

void Camera::pan(float dx_pixels, float dy_pixels, int viewport_height) {
  if (viewport_height <= 0) return;
  // World units per pixel in the plane through the target, perpendicular to the view direction.
  const float half_height = state_.distance * std::tan(glm::radians(state_.fov_degrees) * 0.5f);
  const float world_per_pixel = 2.f * half_height / static_cast<float>(viewport_height);
  const glm::mat4 view = view_matrix();
  const glm::vec3 right{view[0][0], view[1][0], view[2][0]};
  const glm::vec3 up{view[0][1], view[1][1], view[2][1]};
  // The scene follows the cursor, so the target moves the opposite way in view space.
  CameraState s = state_;
  s.target += (-dx_pixels * right + dy_pixels * up) * world_per_pixel;
  set_state(s);
}

void Camera::zoom(float wheel_steps) {
  CameraState s = state_;
  s.distance *= std::pow(zoom_factor_per_step, wheel_steps);
  set_state(s);
}

void Camera::fit(const surfrec::Vec3f& lo, const surfrec::Vec3f& hi) {
  fit(lo, hi, 1.f);
}

void Camera::fit(const surfrec::Vec3f& lo, const surfrec::Vec3f& hi, float min_aspect) {
  glm::vec3 a = to_glm(lo), b = to_glm(hi);
  if (!finite(a) || !finite(b)) return;
  a = glm::min(to_glm(lo), to_glm(hi));
  b = glm::max(to_glm(lo), to_glm(hi));
  fit_centre_ = 0.5f * (a + b);
  fit_radius_ = 0.5f * glm::length(b - a);
  if (!(fit_radius_ > 0.f)) fit_radius_ = std::max(1e-3f, 1e-3f * glm::length(fit_centre_));
  has_fit_ = true;

  const auto distance_for = [&](float fov_degrees) {
    // The bounding sphere must fit both the vertical and the narrowest horizontal half-angle.
    const float half_vertical = glm::radians(fov_degrees) * 0.5f;
    const float aspect = std::isfinite(min_aspect) && min_aspect > 0.f ? std::min(min_aspect, 1.f) : 1.f;
    const float half_horizontal = std::atan(aspect * std::tan(half_vertical));
    const float half_angle = std::min(half_vertical, half_horizontal);
    return kFitMargin * fit_radius_ / std::sin(half_angle);
  };

  CameraState s = state_;
  s.target = fit_centre_;
  s.distance = distance_for(s.fov_degrees);
  set_state(s);

  fitted_state_ = CameraState{};
  fitted_state_.target = fit_centre_;
  fitted_state_.distance = distance_for(fitted_state_.fov_degrees);
}

void Camera::reset() {
  set_state(has_fit_ ? fitted_state_ : CameraState{});
}

glm::vec3 Camera::forward() const {
  const float yaw = glm::radians(state_.yaw_degrees);
  const float pitch = glm::radians(state_.pitch_degrees);
  // Direction from the target to the eye, negated.
  const glm::vec3 to_eye{std::cos(pitch) * std::sin(yaw), std::sin(pitch), std::cos(pitch) * std::cos(yaw)};
  return -to_eye;
}

glm::vec3 Camera::eye() const {
  return state_.target - state_.distance * forward();
}

glm::mat4 Camera::view_matrix() const {
  return glm::lookAt(eye(), state_.target, glm::vec3(0.f, 1.f, 0.f));
}

glm::vec2 Camera::clip_planes() const {
  const glm::vec3 centre = has_fit_ ? fit_centre_ : state_.target;
  const float radius = has_fit_ ? fit_radius_ : state_.distance;
  const float centre_depth = glm::dot(centre - eye(), forward());
  float far_plane = std::max(centre_depth + 1.5f * radius, 2.f * state_.distance);
  float near_plane = std::max(centre_depth - 1.5f * radius, far_plane * 1e-4f);
  near_plane = std::min(near_plane, 0.5f * state_.distance);
  if (!(far_plane > near_plane)) far_plane = near_plane * 2.f;
  return {near_plane, far_plane};
}

glm::mat4 Camera::projection_matrix(float aspect) const {
  if (!(aspect > 0.f) || !std::isfinite(aspect)) aspect = 1.f;
  const glm::vec2 planes = clip_planes();
  return glm::perspective(glm::radians(state_.fov_degrees), aspect, planes.x, planes.y);
}

nlohmann::json to_json(const CameraState& s) {
  return nlohmann::json{{"target", {s.target.x, s.target.y, s.target.z}},
                        {"distance", s.distance},
                        {"yaw", s.yaw_degrees},
                        {"pitch", s.pitch_degrees},
                        {"fov", s.fov_degrees}};
}

namespace {

float finite_number(const nlohmann::json& value, const std::string& pointer) {
  if (!value.is_number()) throw ConfigError(pointer, "must be a number, got " + value.dump());
  const double d = value.get<double>();
  if (!std::isfinite(d) || std::abs(d) > 1e30)
    throw ConfigError(pointer, "must be a finite number, got " + value.dump());
  return static_cast<float>(d);
}

}  // namespace

CameraState camera_state_from_json(const nlohmann::json& j) {
  static const char* const keys[] = {"target", "distance", "yaw", "pitch", "fov"};
  if (!j.is_object())
    throw ConfigError("", "a camera must be an object with keys target, distance, yaw, pitch, fov; got " + j.dump());
  for (const auto& [key, value] : j.items()) {
    if (std::find(std::begin(keys), std::end(keys), key) == std::end(keys))
      throw ConfigError("/" + key, "unknown camera key; the keys are target, distance, yaw, pitch, fov");
  }
  for (const char* key : keys) {
    if (!j.contains(key)) throw ConfigError(std::string("/") + key, "missing camera key");
  }
  CameraState s;
  const nlohmann::json& target = j.at("target");
  if (!target.is_array() || target.size() != 3)
    throw ConfigError("/target", "must be an array of three numbers [x, y, z], got " + target.dump());
  for (int i = 0; i < 3; ++i)
    s.target[i] = finite_number(target[static_cast<std::size_t>(i)], "/target/" + std::to_string(i));
  s.distance = finite_number(j.at("distance"), "/distance");
  if (!(s.distance > 0.f)) throw ConfigError("/distance", "must be greater than 0, got " + j.at("distance").dump());
  s.yaw_degrees = finite_number(j.at("yaw"), "/yaw");
  s.pitch_degrees = finite_number(j.at("pitch"), "/pitch");
  s.fov_degrees = finite_number(j.at("fov"), "/fov");
  if (!(s.fov_degrees > 0.f) || s.fov_degrees >= 180.f)
    throw ConfigError("/fov", "must be between 0 and 180 degrees, got " + j.at("fov").dump());
  Camera clamp;
  clamp.set_state(s);
  return clamp.state();
}

}  // namespace surfrec::viewer
