# ctr_ui_view3d: the live 3D backbone view (BackboneView), VTK hosted in our own QOpenGLWidget
# (shared/spec/VTK-IN-QT6.md). VTK is a private dependency: no VTK type is in backbone_view.h.
#
# Debian's QVTKOpenGLNativeWidget (libvtk9-qt-dev) is built for Qt 5 and must never be linked:
# only plain VTK modules are named below. Naming the components is required, a bare
# find_package(VTK) pulls in VTK's Qt 5 GUI support.
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets)
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore
  CommonDataModel
  CommonMath
  CommonTransforms
  FiltersCore
  FiltersSources
  RenderingCore
  RenderingOpenGL2
  RenderingFreeType
  RenderingUI
  InteractionStyle
)

add_library(ctr_ui_view3d STATIC
  backbone_view.h
  backbone_view.cpp
  backbone_scene.h
  backbone_scene.cpp
  # issue 12: the scene without a widget (the live view's and the exports')
  scene_renderer.h
  scene_renderer.cpp
  vtk_gl_widget.h
  vtk_gl_widget.cpp
  offscreen_renderer.h
  offscreen_renderer.cpp
  vtk_image_widget.h
  vtk_image_widget.cpp
  vtk_events.h
  vtk_events.cpp
)
add_library(ctr::ui_view3d ALIAS ctr_ui_view3d)
set_target_properties(ctr_ui_view3d PROPERTIES AUTOMOC ON)
# Public headers are included as "view3d/backbone_view.h", like the other ui/ libraries.
cmake_path(GET CMAKE_CURRENT_SOURCE_DIR PARENT_PATH _ctr_ui_dir)
target_include_directories(ctr_ui_view3d PUBLIC ${_ctr_ui_dir})
target_link_libraries(ctr_ui_view3d
  PUBLIC ctr::core Qt6::Widgets Qt6::OpenGLWidgets
  PRIVATE Qt6::OpenGL ${VTK_LIBRARIES})
ctrsense_target_defaults(ctr_ui_view3d)
# Registers VTK's object factory overrides (OpenGL2 mappers, FreeType text) in this library's
# translation units; without it vtkPolyDataMapper::New() returns an abstract base.
vtk_module_autoinit(TARGETS ctr_ui_view3d MODULES ${VTK_LIBRARIES})
