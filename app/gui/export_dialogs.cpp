#include "export_dialogs.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QSettings>
#include <QSpinBox>

#include "export/export_file.h"
#include "view3d/backbone_view.h"

namespace ctr::gui {

namespace {

const char* const kFolderKey = "export/lastFolder";

QString lastFolder(QSettings* settings) {
    const QString f = settings ? settings->value(kFolderKey).toString() : QString();
    return !f.isEmpty() && QDir(f).exists() ? f : QDir::homePath();
}

/// The save dialog (asks before overwriting: QFileDialog's default), starting at the last
/// folder with the default name; remembers the folder. Empty if cancelled.
QString askPath(QWidget* parent, QSettings* settings, const QString& title, const QString& sessionName,
                const QString& what) {
    const QString name = ui::defaultExportName(sessionName, what, QStringLiteral("png"));
    const QString path = QFileDialog::getSaveFileName(parent, title, QDir(lastFolder(settings)).filePath(name),
                                                      QStringLiteral("PNG images (*.png)"));
    if (!path.isEmpty() && settings) settings->setValue(kFolderKey, QFileInfo(path).absolutePath());
    return path;
}

}  // namespace

View3dExportDialog::View3dExportDialog(QSettings* settings, QWidget* parent) : QDialog(parent) {
    setWindowTitle(tr("Export 3D view"));
    setObjectName(QStringLiteral("export3dDialog"));
    auto* form = new QFormLayout(this);
    m_width = new QSpinBox(this);
    m_width->setObjectName(QStringLiteral("export3d.width"));
    m_width->setRange(16, ui::kMaxExportWidth);
    m_height = new QSpinBox(this);
    m_height->setObjectName(QStringLiteral("export3d.height"));
    m_height->setRange(16, ui::kMaxExportHeight);
    m_width->setSuffix(tr(" px"));
    m_height->setSuffix(tr(" px"));
    auto* size = new QHBoxLayout;
    size->addWidget(m_width);
    size->addWidget(new QLabel(QStringLiteral("x"), this));
    size->addWidget(m_height);
    form->addRow(tr("Size"), size);
    m_camera = new QComboBox(this);
    m_camera->setObjectName(QStringLiteral("export3d.camera"));
    m_camera->addItems({tr("As now"), tr("Iso"), tr("Front"), tr("Side"), tr("Top")});
    form->addRow(tr("Camera"), m_camera);
    m_transparent = new QCheckBox(tr("Transparent background"), this);
    m_scaleBar = new QCheckBox(tr("Scale bar"), this);
    m_timestamp = new QCheckBox(tr("Time stamp"), this);
    form->addRow(m_transparent);
    form->addRow(m_scaleBar);
    form->addRow(m_timestamp);
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
    form->addRow(buttons);

    const auto value = [settings](const char* key, const QVariant& fallback) {
        return settings ? settings->value(QLatin1String(key), fallback) : fallback;
    };
    m_width->setValue(value("export/3d/width", 1920).toInt());
    m_height->setValue(value("export/3d/height", 1080).toInt());
    m_camera->setCurrentIndex(std::clamp(value("export/3d/camera", 0).toInt(), 0, 4));
    m_transparent->setChecked(value("export/3d/transparent", false).toBool());
    m_scaleBar->setChecked(value("export/3d/scaleBar", false).toBool());
    m_timestamp->setChecked(value("export/3d/timestamp", false).toBool());
}

ui::ExportOptions View3dExportDialog::options(double t) const {
    ui::ExportOptions o;
    o.size = QSize(m_width->value(), m_height->value());
    if (m_camera->currentIndex() > 0) o.camera = static_cast<ui::CameraPreset>(m_camera->currentIndex() - 1);
    o.transparent = m_transparent->isChecked();
    o.scaleBar = m_scaleBar->isChecked();
    if (m_timestamp->isChecked()) o.timestamp = t;
    return o;
}

void View3dExportDialog::remember(QSettings& settings) const {
    settings.setValue("export/3d/width", m_width->value());
    settings.setValue("export/3d/height", m_height->value());
    settings.setValue("export/3d/camera", m_camera->currentIndex());
    settings.setValue("export/3d/transparent", m_transparent->isChecked());
    settings.setValue("export/3d/scaleBar", m_scaleBar->isChecked());
    settings.setValue("export/3d/timestamp", m_timestamp->isChecked());
}

QString export3dView(QWidget* window, ui::BackboneView* view, QSettings* settings, const QString& sessionName,
                  const std::function<void(const QString&)>& message) {
    View3dExportDialog dialog(settings, window);
    if (dialog.exec() != QDialog::Accepted) return {};
    if (settings) dialog.remember(*settings);
    const QString path = askPath(window, settings, QObject::tr("Export 3D view"), sessionName, QStringLiteral("3d"));
    if (path.isEmpty()) return {};
    QString error;
    const QImage image = view->exportImage(dialog.options(view->shownTime()), &error);
    if (image.isNull()) {
        message(QStringLiteral("3D view export: ") + error);
        return {};
    }
    if (!ui::saveImageAtomically(image, path, &error)) {
        message(QStringLiteral("3D view export: ") + error);
        return {};
    }
    return path;
}

QString exportWholeWindow(QWidget* window, QSettings* settings, const QString& sessionName,
                       const std::function<void(const QString&)>& message) {
    const QString path = askPath(window, settings, QObject::tr("Export window"), sessionName, QStringLiteral("window"));
    if (path.isEmpty()) return {};
    const QImage image = window->grab().toImage();
    QString error;
    if (image.isNull() || !ui::saveImageAtomically(image, path, &error)) {
        message(QStringLiteral("window export: ") + (error.isEmpty() ? QStringLiteral("nothing to grab") : error));
        return {};
    }
    return path;
}

}  // namespace ctr::gui
