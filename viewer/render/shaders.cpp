#include "shaders.hpp"

#include <string>
#include <vector>

#include "surfrec/core/error.hpp"

namespace surfrec::viewer::gl {

// Lighting shared by the mesh and the spheres: a key light from above-left of the eye, a weaker fill
// light, and Blinn-Phong highlights; `n` and `to_eye` are unit vectors in view space.
const char* const version_line = "#version 330 core\n";

const char* const lighting_functions = R"(
vec3 shade(vec3 color, vec3 n, vec3 to_eye) {
  const vec3 key = normalize(vec3(-0.35, 0.55, 1.0));
  const vec3 fill = normalize(vec3(0.6, -0.2, 0.8));
  float diffuse = 0.62 * max(dot(n, key), 0.0) + 0.18 * max(dot(n, fill), 0.0);
  float specular = 0.28 * pow(max(dot(n, normalize(key + to_eye)), 0.0), 48.0);
  return color * (0.22 + diffuse) + vec3(specular);
}
)";

const char* const mesh_vertex_shader = R"(
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 view;
uniform mat4 projection;
out vec3 view_position;
out vec3 view_normal;
void main() {
  vec4 p = view * vec4(position, 1.0);
  view_position = p.xyz;
  view_normal = mat3(view) * normal;
  gl_Position = projection * p;
}
)";

const char* const mesh_fragment_shader = R"(
in vec3 view_position;
in vec3 view_normal;
uniform vec3 base_color;
uniform float opacity;
uniform bool flat_shading;
out vec4 frag_color;
void main() {
  // The face normal from how the position changes across the pixel grid.
  vec3 face_normal = cross(dFdx(view_position), dFdy(view_position));
  vec3 n = view_normal;
  if (flat_shading || dot(n, n) < 1e-20) n = face_normal;
  n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 0.0, 1.0);
  vec3 to_eye = normalize(-view_position);
  if (dot(n, to_eye) < 0.0) n = -n;  // lit from both sides
  frag_color = vec4(shade(base_color, n, to_eye), opacity);
}
)";

// Particles: per-instance centre and value; the quad corner comes from gl_VertexID (triangle strip of 4).
const char* const sphere_vertex_shader = R"(
layout(location = 0) in vec3 center;
layout(location = 1) in float value;
uniform mat4 view;
uniform mat4 projection;
uniform float radius;
out vec3 quad_point;
flat out vec3 sphere_center;
flat out float sphere_value;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)) * 2.0 - 1.0;
  vec3 c = (view * vec4(center, 1.0)).xyz;
  float d = length(c);
  sphere_center = c;
  sphere_value = value;
  if (d <= radius * 1.001) {  // the eye is inside the sphere: drop it
    quad_point = c;
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
    return;
  }
  // A quad through the centre, facing the eye, just large enough to hold the silhouette cone.
  vec3 w = c / d;
  vec3 helper = abs(w.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
  vec3 u = normalize(cross(helper, w));
  vec3 v = cross(w, u);
  float half_size = radius / sqrt(1.0 - (radius * radius) / (d * d));
  quad_point = c + (corner.x * u + corner.y * v) * half_size;
  gl_Position = projection * vec4(quad_point, 1.0);
}
)";

const char* const color_lookup_functions = R"(
uniform sampler2D color_table;
uniform bool use_values;
uniform vec3 uniform_color;
uniform float range_min;
uniform float range_scale;
vec3 particle_color(float value) {
  if (!use_values) return uniform_color;
  float t = range_scale > 0.0 ? (value - range_min) * range_scale : 0.5;
  t = (t >= 0.0) ? min(t, 1.0) : 0.0;
  return texture(color_table, vec2((t * 255.0 + 0.5) / 256.0, 0.5)).rgb;
}
)";

const char* const sphere_fragment_shader = R"(
in vec3 quad_point;
flat in vec3 sphere_center;
flat in float sphere_value;
uniform mat4 projection;
uniform float radius;
out vec4 frag_color;
void main() {
  // Ray from the eye (view-space origin) through this fragment, against the sphere.
  vec3 dir = normalize(quad_point);
  float along = dot(dir, sphere_center);
  vec3 closest = sphere_center - along * dir;  // centre to the ray's closest point, without cancellation
  float h2 = radius * radius - dot(closest, closest);
  if (h2 < 0.0) discard;
  vec3 hit = (along - sqrt(h2)) * dir;
  vec3 n = (hit - sphere_center) / radius;
  vec4 clip = projection * vec4(hit, 1.0);
  float ndc_depth = clip.z / clip.w;
  gl_FragDepth = 0.5 * (gl_DepthRange.diff * ndc_depth + gl_DepthRange.near + gl_DepthRange.far);
  frag_color = vec4(shade(particle_color(sphere_value), normalize(n), -dir), 1.0);
}
)";

const char* const gaussian_vertex_shader = R"(
layout(location = 0) in vec3 center;
layout(location = 1) in float value;
uniform mat4 view;
uniform mat4 projection;
uniform float radius;
out vec2 offset;
flat out float splat_value;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)) * 2.0 - 1.0;
  vec3 c = (view * vec4(center, 1.0)).xyz;
  offset = corner * 3.0;  // in standard deviations; sigma = radius / 2, the quad spans 3 sigma
  splat_value = value;
  gl_Position = projection * vec4(c + vec3(corner * 1.5 * radius, 0.0), 1.0);
}
)";

const char* const gaussian_fragment_shader = R"(
in vec2 offset;
flat in float splat_value;
uniform float peak_opacity;
out vec4 frag_color;
void main() {
  float alpha = peak_opacity * exp(-0.5 * dot(offset, offset));
  if (alpha < 1.0 / 255.0) discard;
  frag_color = vec4(particle_color(splat_value) * alpha, alpha);  // premultiplied
}
)";

namespace {

std::string shader_log(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> text(static_cast<std::size_t>(length > 0 ? length : 1), '\0');
  glGetShaderInfoLog(shader, static_cast<GLsizei>(text.size()), nullptr, text.data());
  return text.data();
}

std::string program_log(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> text(static_cast<std::size_t>(length > 0 ? length : 1), '\0');
  glGetProgramInfoLog(program, static_cast<GLsizei>(text.size()), nullptr, text.data());
  return text.data();
}

GLuint compile(GLenum stage, const std::vector<const char*>& parts, const std::string& what) {
  const GLuint shader = glCreateShader(stage);
  glShaderSource(shader, static_cast<GLsizei>(parts.size()), parts.data(), nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = shader_log(shader);
    glDeleteShader(shader);
    throw Error("the " + what + (stage == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                " shader does not compile: " + log);
  }
  return shader;
}

}  // namespace

GLuint build_program(const std::vector<const char*>& vertex_parts, const std::vector<const char*>& fragment_parts,
                     const std::string& what) {
  const GLuint vertex = compile(GL_VERTEX_SHADER, vertex_parts, what);
  GLuint fragment = 0;
  try {
    fragment = compile(GL_FRAGMENT_SHADER, fragment_parts, what);
  } catch (...) {
    glDeleteShader(vertex);
    throw;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, fragment);
  glLinkProgram(program);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = program_log(program);
    glDeleteProgram(program);
    throw Error("the " + what + " shader program does not link: " + log);
  }
  return program;
}

}  // namespace surfrec::viewer::gl
