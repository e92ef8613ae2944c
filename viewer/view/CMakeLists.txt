# surfrec_viewer_view: the viewer's camera and colour maps. No OpenGL, so it is unit-tested anywhere.
find_package(glm REQUIRED)

add_library(surfrec_viewer_view STATIC
  camera.cpp
  color_map.cpp
)
add_library(surfrec::viewer_view ALIAS surfrec_viewer_view)
# Both `#include "view/camera.hpp"` and `#include "camera.hpp"` work.
target_include_directories(surfrec_viewer_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(surfrec_viewer_view PUBLIC surfrec::core glm::glm nlohmann_json::nlohmann_json)
