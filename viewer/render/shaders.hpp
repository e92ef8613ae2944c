#pragma once
// GLSL sources of the renderer, and program building. A shader is compiled from several parts:
// version_line, then the shared functions it uses, then its own body.

#include <string>
#include <vector>

#include "gl_loader.hpp"

namespace surfrec::viewer::gl {

extern const char* const version_line;            ///< "#version 330 core"
extern const char* const lighting_functions;      ///< vec3 shade(color, normal, to_eye)
extern const char* const color_lookup_functions;  ///< vec3 particle_color(value) and its uniforms

/// Triangle mesh (smooth, flat, wireframe, transparent).
extern const char* const mesh_vertex_shader;
extern const char* const mesh_fragment_shader;  ///< needs lighting_functions
/// Instanced eye-facing quads ray-casting one sphere each (writes gl_FragDepth).
extern const char* const sphere_vertex_shader;
extern const char* const sphere_fragment_shader;  ///< needs lighting_functions, color_lookup_functions
/// Instanced view-aligned quads with a Gaussian footprint (premultiplied alpha).
extern const char* const gaussian_vertex_shader;
extern const char* const gaussian_fragment_shader;  ///< needs color_lookup_functions

/// Compiles and links a program from source parts; throws surfrec::Error with the driver's log (naming `what`).
GLuint build_program(const std::vector<const char*>& vertex_parts, const std::vector<const char*>& fragment_parts,
                     const std::string& what);

}  // namespace surfrec::viewer::gl
