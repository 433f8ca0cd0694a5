#include "plot_export_dialog.h"

#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>

#include "export/export_file.h"
#include "widgets/wrench_plot.h"

namespace ctr::gui {

namespace {

const char* const kKeyWidth = "export/plots/width";
const char* const kKeyHeight = "export/plots/height";
const char* const kKeyWhich = "export/plots/which";
const char* const kKeyFormat = "export/plots/format";
const char* const kKeyFolder = "export/plots/folder";

/// A remembered whole number in [lo, hi], else `fallback` (unparsable or out of range: the
/// default, not the nearest extreme).
int settingInt(const QSettings* s, const char* key, int lo, int hi, int fallback) {
    if (!s) return fallback;
    bool ok = false;
    const int v = s->value(key).toString().toInt(&ok);
    return ok && v >= lo && v <= hi ? v : fallback;
}

}  // namespace

PlotExportDialog::PlotExportDialog(const ui::WrenchPlot& plot, QSettings* settings, QString sessionName,
                                   QWidget* parent)
    : QDialog(parent), m_plot(plot), m_settings(settings), m_sessionName(std::move(sessionName)) {
    setWindowTitle(tr("Export plots"));
    auto* form = new QFormLayout(this);
    m_which = new QComboBox(this);
    m_which->setObjectName("export.which");
    m_which->addItem(tr("All plots in one image"), "all");
    m_which->addItem(tr("Forces"), "forces");
    m_which->addItem(tr("Moments"), "moments");
    form->addRow(tr("Plots:"), m_which);
    m_format = new QComboBox(this);
    m_format->setObjectName("export.format");
    m_format->addItem(tr("PNG image"), "png");
    m_format->addItem(tr("SVG (vector)"), "svg");
    form->addRow(tr("Format:"), m_format);
    auto makeSpin = [&](int lo, const char* name) {
        auto* spin = new QSpinBox(this);
        spin->setObjectName(name);
        spin->setRange(lo, kMaxSide);
        spin->setSuffix(tr(" px"));
        return spin;
    };
    m_width = makeSpin(kMinWidth, "export.width");
    m_height = makeSpin(kMinHeight, "export.height");
    auto* sizeRow = new QHBoxLayout;
    sizeRow->addWidget(m_width);
    sizeRow->addWidget(new QLabel(QStringLiteral("x"), this));
    sizeRow->addWidget(m_height);
    form->addRow(tr("Size:"), sizeRow);
    form->addRow(new QLabel(tr("What the wrench plot shows now: its time window, data and ranges."), this));
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    buttons->button(QDialogButtonBox::Ok)->setText(tr("Export..."));
    connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
    form->addRow(buttons);

    m_width->setValue(settingInt(m_settings, kKeyWidth, kMinWidth, kMaxSide, kDefaultSize.width()));
    m_height->setValue(settingInt(m_settings, kKeyHeight, kMinHeight, kMaxSide, kDefaultSize.height()));
    if (m_settings) {
        const int which = m_which->findData(m_settings->value(kKeyWhich).toString());
        if (which >= 0) m_which->setCurrentIndex(which);
        const int format = m_format->findData(m_settings->value(kKeyFormat).toString());
        if (format >= 0) m_format->setCurrentIndex(format);
    }
}

std::vector<ui::WrenchPlotKind> PlotExportDialog::plots() const {
    const QString which = m_which->currentData().toString();
    if (which == QLatin1String("forces")) return {ui::WrenchPlotKind::Forces};
    if (which == QLatin1String("moments")) return {ui::WrenchPlotKind::Moments};
    return {ui::WrenchPlotKind::Forces, ui::WrenchPlotKind::Moments};
}

QString PlotExportDialog::format() const {
    return m_format->currentData().toString();
}

QSize PlotExportDialog::imageSize() const {
    return {m_width->value(), m_height->value()};
}

void PlotExportDialog::setChoices(const std::vector<ui::WrenchPlotKind>& plots, const QString& format,
                                  const QSize& size) {
    m_which->setCurrentIndex(plots.size() == 1 ? (plots[0] == ui::WrenchPlotKind::Forces ? 1 : 2) : 0);
    const int f = m_format->findData(format);
    if (f >= 0) m_format->setCurrentIndex(f);
    m_width->setValue(size.width());
    m_height->setValue(size.height());
}

QString PlotExportDialog::defaultPath() const {
    QString folder = m_settings ? m_settings->value(kKeyFolder).toString() : QString();
    if (folder.isEmpty() || !QFileInfo(folder).isDir()) folder = QDir::homePath();
    return QDir(folder).filePath(ui::defaultExportName(m_sessionName, QStringLiteral("plots"), format()));
}

bool PlotExportDialog::exportTo(const QString& path, QString* error) {
    const ui::WrenchFigure figure = m_plot.exportFigure(imageSize(), plots());
    if (!ui::writeWrenchFigure(figure, path, error)) return false;
    remember(path);
    return true;
}

void PlotExportDialog::remember(const QString& path) const {
    if (!m_settings) return;
    m_settings->setValue(kKeyWidth, m_width->value());
    m_settings->setValue(kKeyHeight, m_height->value());
    m_settings->setValue(kKeyWhich, m_which->currentData());
    m_settings->setValue(kKeyFormat, format());
    m_settings->setValue(kKeyFolder, QFileInfo(path).absolutePath());
}

void exportPlots(QWidget* parent, const ui::WrenchPlot& plot, QSettings* settings, const QString& sessionName,
                 const std::function<void(const QString&)>& log, const std::function<void(const QString&)>& done) {
    PlotExportDialog dialog(plot, settings, sessionName, parent);
    if (dialog.exec() != QDialog::Accepted) return;
    const QString filter = dialog.format() == QLatin1String("svg") ? QObject::tr("SVG images (*.svg)")
                                                                   : QObject::tr("PNG images (*.png)");
    // QFileDialog asks before replacing an existing file (DontConfirmOverwrite is not set).
    QString path = QFileDialog::getSaveFileName(parent, QObject::tr("Export plots"), dialog.defaultPath(), filter);
    if (path.isEmpty()) return;
    if (ui::wrenchFigureFormat(path).isEmpty()) {
        path += QLatin1Char('.') + dialog.format();
        // The save dialog asked about the name without the extension: ask about this one.
        if (QFileInfo::exists(path) &&
            QMessageBox::question(parent, QObject::tr("Export plots"),
                                  QObject::tr("%1 already exists. Replace it?").arg(path)) != QMessageBox::Yes)
            return;
    }
    QString error;
    if (!dialog.exportTo(path, &error)) {
        log(QStringLiteral("plots: ") + error);
        return;
    }
    if (done) done(path);
}

}  // namespace ctr::gui
