#include "view3d/vtk_events.h"

#include <vtkCommand.h>
#include <vtkRenderWindowInteractor.h>

#include <QKeyEvent>
#include <QMouseEvent>
#include <QWheelEvent>
#include <QWidget>
#include <cmath>

namespace ctr::ui::detail {

namespace {

void setPointerInfo(vtkRenderWindowInteractor* interactor, const QWidget* widget,
                    const QPointF& pos, Qt::KeyboardModifiers mods, int repeat = 0) {
    // VTK wants device pixels with the origin at the bottom left.
    const qreal dpr = widget->devicePixelRatioF();
    const int x = static_cast<int>(std::lround(pos.x() * dpr));
    const int y = static_cast<int>(std::lround(pos.y() * dpr));
    interactor->SetEventInformationFlipY(x, y, mods.testFlag(Qt::ControlModifier) ? 1 : 0,
                                         mods.testFlag(Qt::ShiftModifier) ? 1 : 0, 0, repeat);
    interactor->SetAltKey(mods.testFlag(Qt::AltModifier) ? 1 : 0);
}

unsigned long buttonEvent(Qt::MouseButton b, bool press) {
    switch (b) {
        case Qt::LeftButton:
            return press ? vtkCommand::LeftButtonPressEvent : vtkCommand::LeftButtonReleaseEvent;
        case Qt::MiddleButton:
            return press ? vtkCommand::MiddleButtonPressEvent
                         : vtkCommand::MiddleButtonReleaseEvent;
        case Qt::RightButton:
            return press ? vtkCommand::RightButtonPressEvent : vtkCommand::RightButtonReleaseEvent;
        default:
            return vtkCommand::NoEvent;
    }
}

void forwardKey(vtkRenderWindowInteractor* interactor, QKeyEvent* e, unsigned long vtkEvent) {
    const QByteArray text = e->text().toLatin1();
    const Qt::KeyboardModifiers mods = e->modifiers();
    interactor->SetKeyEventInformation(
        mods.testFlag(Qt::ControlModifier) ? 1 : 0, mods.testFlag(Qt::ShiftModifier) ? 1 : 0,
        text.isEmpty() ? '\0' : text.at(0), e->isAutoRepeat() ? 1 : 0,
        text.isEmpty() ? nullptr : text.constData());
    interactor->InvokeEvent(vtkEvent, nullptr);
}

}  // namespace

bool forwardToVtk(vtkRenderWindowInteractor* interactor, const QWidget* widget, QEvent* event) {
    switch (event->type()) {
        case QEvent::MouseButtonPress:
        case QEvent::MouseButtonDblClick:
        case QEvent::MouseButtonRelease: {
            auto* e = static_cast<QMouseEvent*>(event);
            const bool press = event->type() != QEvent::MouseButtonRelease;
            setPointerInfo(interactor, widget, e->position(), e->modifiers(),
                           event->type() == QEvent::MouseButtonDblClick ? 1 : 0);
            if (const unsigned long ev = buttonEvent(e->button(), press); ev != vtkCommand::NoEvent)
                interactor->InvokeEvent(ev, nullptr);
            e->accept();
            return true;
        }
        case QEvent::MouseMove: {
            auto* e = static_cast<QMouseEvent*>(event);
            setPointerInfo(interactor, widget, e->position(), e->modifiers());
            interactor->InvokeEvent(vtkCommand::MouseMoveEvent, nullptr);
            e->accept();
            return true;
        }
        case QEvent::Wheel: {
            auto* e = static_cast<QWheelEvent*>(event);
            setPointerInfo(interactor, widget, e->position(), e->modifiers());
            const int dy = e->angleDelta().y();
            if (dy > 0) interactor->InvokeEvent(vtkCommand::MouseWheelForwardEvent, nullptr);
            if (dy < 0) interactor->InvokeEvent(vtkCommand::MouseWheelBackwardEvent, nullptr);
            e->accept();
            return true;
        }
        case QEvent::KeyPress:
            forwardKey(interactor, static_cast<QKeyEvent*>(event), vtkCommand::KeyPressEvent);
            return false;
        case QEvent::KeyRelease:
            forwardKey(interactor, static_cast<QKeyEvent*>(event), vtkCommand::KeyReleaseEvent);
            return false;
        case QEvent::Enter:
            interactor->InvokeEvent(vtkCommand::EnterEvent, nullptr);
            return false;
        case QEvent::Leave:
            interactor->InvokeEvent(vtkCommand::LeaveEvent, nullptr);
            return false;
        default:
            return false;
    }
}

}  // namespace ctr::ui::detail
