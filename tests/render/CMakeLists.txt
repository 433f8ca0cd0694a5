# The 3D backbone view (ui/view3d). Pixel tests need OpenGL, so they run under Xvfb on the xcb
# platform (label render); the placeholder test runs on the offscreen platform (label ui).
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets OpenGLWidgets Test)

# Both ways of presenting the live view (BackboneView::Presentation): the QOpenGLWidget for
# hardware OpenGL, the offscreen-rendered image for software OpenGL (the default under Xvfb).
ctrsense_add_render_test(NAME tst_backbone_view SOURCES tst_backbone_view.cpp
                         LIBS ctr::ui_view3d Qt6::Widgets Qt6::OpenGLWidgets
                         ENVIRONMENT CTRSENSE_3D_PRESENTATION=gl)
ctrsense_add_render_run(NAME tst_backbone_view_image TARGET tst_backbone_view
                        ENVIRONMENT CTRSENSE_3D_PRESENTATION=image)
ctrsense_add_test(NAME tst_backbone_view_placeholder SOURCES tst_backbone_view_placeholder.cpp
                  LIBS ctr::ui_view3d Qt6::Widgets Qt6::OpenGLWidgets LABELS ui)

# Issue 12, "3D view" export: the scene without a widget (a QGuiApplication only), its export
# options and the tiled path (CTRSENSE_TEST_MAX_RENDER_SIZE forces small passes in the test).
ctrsense_add_render_test(NAME tst_scene_renderer SOURCES tst_scene_renderer.cpp
                         LIBS ctr::ui_view3d Qt6::Gui)
