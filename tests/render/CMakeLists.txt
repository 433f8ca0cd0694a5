# The 3D backbone view (ui/view3d). Pixel tests need OpenGL, so they run under Xvfb on the xcb
# platform (label render); the placeholder test runs on the offscreen platform (label ui).
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets OpenGLWidgets Test)

ctrsense_add_render_test(NAME tst_backbone_view SOURCES tst_backbone_view.cpp
                         LIBS ctr::ui_view3d Qt6::Widgets Qt6::OpenGLWidgets)
ctrsense_add_test(NAME tst_backbone_view_placeholder SOURCES tst_backbone_view_placeholder.cpp
                  LIBS ctr::ui_view3d Qt6::Widgets Qt6::OpenGLWidgets LABELS ui)
