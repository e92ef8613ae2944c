#pragma once
/// \file
/// \brief The viewer's orbit camera: a state a person can type in as numbers, mouse/keyboard
/// gestures that change it, and the view and projection matrices it gives. No OpenGL here.

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "surfrec/core/types.hpp"

namespace surfrec::viewer {

/// \brief Everything that defines the view, in units a person can type in.
///
/// The eye sits on a sphere of radius `distance` around `target`: `yaw_degrees` turns around the
/// world up axis (+Y), `pitch_degrees` lifts the eye above the XZ plane. With yaw = pitch = 0 the
/// eye is on the +Z side of the target, looking along -Z.
struct CameraState {
  glm::vec3 target{0.f};       ///< orbit centre (world units)
  float distance = 1.f;        ///< eye to target (world units, > 0)
  float yaw_degrees = 30.f;    ///< around +Y; kept in [-180, 180)
  float pitch_degrees = 20.f;  ///< elevation, clamped to [-Camera::max_pitch_degrees, Camera::max_pitch_degrees]
  float fov_degrees = 45.f;  ///< vertical field of view, clamped to [Camera::min_fov_degrees, Camera::max_fov_degrees]
};

/// \brief Orbit/pan/zoom camera around a target point with +Y up.
class Camera {
 public:
  /// \brief Degrees of yaw (horizontal drag) or pitch (vertical drag) per pixel of mouse motion.
  static constexpr float orbit_degrees_per_pixel = 0.3f;
  /// \brief Distance factor of one wheel step: zoom(1) multiplies the distance by this.
  static constexpr float zoom_factor_per_step = 0.9f;
  /// \brief Pitch limit, short of the poles where the view direction would be parallel to up.
  static constexpr float max_pitch_degrees = 89.f;
  /// \brief Field-of-view limits applied by set_state().
  static constexpr float min_fov_degrees = 5.f;
  static constexpr float max_fov_degrees = 150.f;  ///< \copydoc min_fov_degrees

  /// \brief A camera at the default orientation, looking at the origin from distance 1.
  Camera();

  const CameraState& state() const { return state_; }
  /// \brief Replaces the state; clamps pitch, field of view and distance, wraps yaw, and replaces
  /// non-finite numbers by the current ones.
  void set_state(const CameraState& s);

  /// \brief Left-drag: adds `dx_pixels * orbit_degrees_per_pixel` to yaw and
  /// `dy_pixels * orbit_degrees_per_pixel` to pitch (dragging down looks from higher up).
  void orbit(float dx_pixels, float dy_pixels);
  /// \brief Keyboard orbit: adds the given degrees to yaw and pitch.
  void key_orbit(float yaw_degrees, float pitch_degrees);
  /// \brief Drag with the pan button: moves the target in the view plane so that the scene follows
  /// the cursor (a point at the target's depth stays under the cursor). Pixel y grows downwards.
  void pan(float dx_pixels, float dy_pixels, int viewport_height);
  /// \brief Mouse wheel: multiplies the distance by `zoom_factor_per_step ^ wheel_steps`
  /// (> 0 moves closer). The distance stays above a small positive minimum.
  void zoom(float wheel_steps);

  /// \brief Centres on the box and sets the distance so that the whole box is in view for any
  /// viewport at least as wide as it is high; keeps yaw, pitch and field of view.
  /// The box is remembered for reset() and for the near/far planes.
  void fit(const surfrec::Vec3f& lo, const surfrec::Vec3f& hi);
  /// \brief Same, for viewports of aspect ratio (width / height) down to `min_aspect`.
  void fit(const surfrec::Vec3f& lo, const surfrec::Vec3f& hi, float min_aspect);
  /// \brief Back to the last fit with the default orientation (CameraState's defaults); before any
  /// fit, back to a default CameraState.
  void reset();

  /// \brief Eye position in world coordinates.
  glm::vec3 eye() const;
  /// \brief Unit vector from the eye towards the target.
  glm::vec3 forward() const;
  /// \brief World-to-view matrix (right-handed, the eye looks along -Z of view space).
  glm::mat4 view_matrix() const;
  /// \brief Perspective projection (OpenGL clip conventions, depth in [-1, 1]); the near and far
  /// planes enclose the fitted box (or a sphere of radius `distance` around the target before any
  /// fit) as seen from the current eye.
  glm::mat4 projection_matrix(float aspect) const;
  /// \brief Near and far plane distances used by projection_matrix().
  glm::vec2 clip_planes() const;

 private:
  float minimum_distance() const;
  float maximum_distance() const;

  CameraState state_;
  bool has_fit_ = false;
  glm::vec3 fit_centre_{0.f};
  float fit_radius_ = 0.f;  ///< half the diagonal of the fitted box
  CameraState fitted_state_;
};

/// \brief `{"target":[x,y,z],"distance":d,"yaw":deg,"pitch":deg,"fov":deg}`.
nlohmann::json to_json(const CameraState& s);

/// \brief Parses the object written by to_json(). All five keys are required and no other key is
/// allowed; the result is clamped like Camera::set_state().
/// \throw surfrec::ConfigError with the JSON pointer of the bad key (e.g. `/distance`) when a key
/// is missing or unknown, not a finite number (or array of three), or `distance`/`fov` is not > 0.
CameraState camera_state_from_json(const nlohmann::json& j);

}  // namespace surfrec::viewer
