#pragma once
// Private to ctr_ui_view3d: Qt input events to a VTK interactor, for both ways of presenting the
// view (VtkGlWidget, VtkImageWidget). The trackball camera style does the rest: left drag
// rotates (shift+left pans, ctrl+left spins), middle pans, right drag and the wheel zoom.

class QEvent;
class QWidget;
class vtkRenderWindowInteractor;

namespace ctr::ui::detail {

/// Forwards mouse, wheel, key, enter and leave events on `widget` to `interactor`. True when
/// the event is consumed (mouse and wheel); false for everything else, which the widget's own
/// handling then sees: keys go on to the parent (BackboneView's shortcuts), and VTK never gets
/// a CharEvent (vtkInteractorStyle's character commands - w wireframe, 3 stereo, e/q exit,
/// r reset - would fight those shortcuts).
bool forwardToVtk(vtkRenderWindowInteractor* interactor, const QWidget* widget, QEvent* event);

}  // namespace ctr::ui::detail
