# Camera and colour-map unit tests (no display needed).
surfrec_add_test(viewer_view_test camera_test.cpp color_map_test.cpp LIBS surfrec_viewer_view)
