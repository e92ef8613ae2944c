#pragma once
// The OpenGL declarations the renderer uses, from glad (glad2 generated into the build tree, or the
// glad 0.1 package where the generator is not available), and the one-time function loading.

#if SURFREC_GLAD_VERSION == 2
#include <glad/gl.h>
#else
#include <glad/glad.h>
#endif

namespace surfrec::viewer::gl {

/// Loads the GL functions of the current context on first use; throws surfrec::Error if there is no
/// current context or it does not provide OpenGL 3.3.
void load_functions();

/// The first GL error since the last call, as text ("GL_INVALID_OPERATION"), or an empty string.
const char* error_name(GLenum error);

}  // namespace surfrec::viewer::gl
