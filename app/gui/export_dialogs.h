#pragma once
/// File > Export (issue 12, "3D view" and "Whole window"): the 3D view at a size independent of
/// the window (a small dialog: size, camera, transparency, scale bar, time stamp) and the whole
/// window as PNG. Default names from ctr::ui::defaultExportName, the last folder and size
/// remembered in the window's settings under export/..., files written atomically; the file
/// dialog asks before overwriting. A failed export is reported through `message`.

#include <QDialog>
#include <QString>
#include <functional>
#include <optional>

#include "view3d/scene_renderer.h"

class QCheckBox;
class QComboBox;
class QSettings;
class QSpinBox;

namespace ctr::ui {
class BackboneView;
}

namespace ctr::gui {

/// The 3D view's export settings: size (default the last used), camera (as now or a preset),
/// transparent background, scale bar, time stamp.
class View3dExportDialog : public QDialog {
    Q_OBJECT
public:
    /// Starts from the values remembered in `settings` (may be null: the defaults).
    View3dExportDialog(QSettings* settings, QWidget* parent);
    /// The options chosen (timestamp: set to `t` when its box is ticked).
    ui::ExportOptions options(double t) const;
    /// Remembers the choices under export/3d/... in `settings`.
    void remember(QSettings& settings) const;

private:
    QSpinBox* m_width = nullptr;
    QSpinBox* m_height = nullptr;
    QComboBox* m_camera = nullptr;
    QCheckBox* m_transparent = nullptr;
    QCheckBox* m_scaleBar = nullptr;
    QCheckBox* m_timestamp = nullptr;
};

/// The whole File > Export > 3D view... step: the dialog, the file dialog (default name from
/// the session's name, the last folder), the render and the atomic write. Returns the path
/// written, empty when cancelled or failed; `message` gets a failure ("3D view export: <why>").
QString export3dView(QWidget* window, ui::BackboneView* view, QSettings* settings, const QString& sessionName,
                  const std::function<void(const QString&)>& message);

/// File > Export > Whole window (PNG)...: QWidget::grab of `window`, as above.
QString exportWholeWindow(QWidget* window, QSettings* settings, const QString& sessionName,
                       const std::function<void(const QString&)>& message);

}  // namespace ctr::gui
