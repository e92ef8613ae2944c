# surfrec_viewer_render: the OpenGL 3.3 core scene renderer (mesh, particles, screenshots).
# Without OpenGL, a GL loader or stb the renderer (and so the viewer application) is not built.
find_package(OpenGL QUIET)
if(NOT TARGET OpenGL::GL)
  message(WARNING "OpenGL not found: the viewer's renderer is not built")
  return()
endif()

# GL loader: glad2 generated into the build tree by the python3-glad generator; where the generator is
# missing (e.g. Windows with vcpkg), the glad package found by find_package(glad CONFIG).
find_program(SURFREC_GLAD_GENERATOR glad)
if(SURFREC_GLAD_GENERATOR)
  set(glad_dir ${CMAKE_CURRENT_BINARY_DIR}/glad)
  add_custom_command(
    OUTPUT ${glad_dir}/src/gl.c ${glad_dir}/include/glad/gl.h ${glad_dir}/include/KHR/khrplatform.h
    COMMAND ${SURFREC_GLAD_GENERATOR} --quiet --reproducible --api gl:core=3.3 --extensions=
            --out-path ${glad_dir} c --loader
    COMMENT "Generating the OpenGL 3.3 core loader (glad)"
    VERBATIM)
  add_library(surfrec_glad STATIC ${glad_dir}/src/gl.c)
  target_include_directories(surfrec_glad PUBLIC ${glad_dir}/include)
  target_link_libraries(surfrec_glad PUBLIC ${CMAKE_DL_LIBS})
  set_target_properties(surfrec_glad PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(surfrec_glad_target surfrec_glad)
  set(surfrec_glad_version 2)
else()
  find_package(glad CONFIG QUIET)
  if(NOT TARGET glad::glad)
    message(WARNING "Neither the glad generator (python3-glad) nor a glad package found: the viewer's renderer is not built")
    return()
  endif()
  set_target_properties(glad::glad PROPERTIES IMPORTED_GLOBAL TRUE)  # linked through the static library
  set(surfrec_glad_target glad::glad)
  set(surfrec_glad_version 1)
endif()

# stb_image_write / stb_image: Debian's libstb holds the implementations; elsewhere (vcpkg's header-only
# stb) they are compiled into this library.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(STB QUIET IMPORTED_TARGET GLOBAL stb)
endif()
if(TARGET PkgConfig::STB)
  set(surfrec_stb_target PkgConfig::STB)
  set(surfrec_stb_compiled OFF)
else()
  find_path(SURFREC_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb)
  if(NOT SURFREC_STB_INCLUDE_DIR)
    message(WARNING "stb (stb_image_write.h) not found: the viewer's renderer is not built")
    return()
  endif()
  add_library(surfrec_stb INTERFACE)
  target_include_directories(surfrec_stb INTERFACE ${SURFREC_STB_INCLUDE_DIR})
  set(surfrec_stb_target surfrec_stb)
  set(surfrec_stb_compiled ON)
endif()
# For the tests, which read PNGs back.
add_library(surfrec_viewer_stb INTERFACE)
target_link_libraries(surfrec_viewer_stb INTERFACE ${surfrec_stb_target})

add_library(surfrec_viewer_render STATIC
  scene_renderer.cpp
  shaders.cpp
  framebuffer_png.cpp
)
add_library(surfrec::viewer_render ALIAS surfrec_viewer_render)
target_include_directories(surfrec_viewer_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(surfrec_viewer_render
  PUBLIC surfrec_viewer_view OpenGL::GL
  PRIVATE ${surfrec_glad_target} ${surfrec_stb_target})
target_compile_definitions(surfrec_viewer_render PRIVATE SURFREC_GLAD_VERSION=${surfrec_glad_version})
if(surfrec_stb_compiled)
  target_compile_definitions(surfrec_viewer_render PRIVATE SURFREC_COMPILE_STB)
endif()
