#pragma once
/// File > Export > Plots... (issue 12): the wrench plots as the live plot shows them now (its
/// window and data), each plot alone or all in one image, PNG or SVG, at a chosen size. The
/// size, the choices and the last folder are remembered in the window's QSettings under
/// export/plots/...; the default file name is defaultExportName(session, "plots", ext). The
/// painting is the live plot's own (ui/export/plot_export.h through WrenchPlot::exportFigure).
/// GUI thread only.

#include <QDialog>
#include <QSize>
#include <QString>
#include <functional>
#include <vector>

#include "export/plot_export.h"

class QComboBox;
class QSettings;
class QSpinBox;

namespace ctr::ui {
class WrenchPlot;
}

namespace ctr::gui {

class PlotExportDialog : public QDialog {
    Q_OBJECT

public:
    static constexpr int kMinWidth = 200, kMinHeight = 150, kMaxSide = 16384;
    static constexpr QSize kDefaultSize{1600, 900};

    /// `settings` may be null (nothing remembered); `sessionName` names the default file
    /// (empty: "ctrsense").
    PlotExportDialog(const ui::WrenchPlot& plot, QSettings* settings, QString sessionName,
                     QWidget* parent = nullptr);

    /// The choices: which plots (both, forces, moments), the format ("png", "svg"), the size.
    std::vector<ui::WrenchPlotKind> plots() const;
    QString format() const;
    QSize imageSize() const;
    void setChoices(const std::vector<ui::WrenchPlotKind>& plots, const QString& format, const QSize& size);
    /// The last folder (remembered; the home folder at first) and the default name in it.
    QString defaultPath() const;

    /// Writes the figure of the current choices to `path` (atomically: no half file) and
    /// remembers the choices, the size and the folder. False with `error` ("<path>: <reason>").
    bool exportTo(const QString& path, QString* error);

private:
    void remember(const QString& path) const;

    const ui::WrenchPlot& m_plot;
    QSettings* m_settings;
    QString m_sessionName;
    QComboBox* m_which = nullptr;
    QComboBox* m_format = nullptr;
    QSpinBox* m_width = nullptr;
    QSpinBox* m_height = nullptr;
};

/// The whole menu action: the dialog, then the save dialog (which asks before overwriting), then
/// the write. A failed write goes to `log` ("plots: <path>: <reason>"); `done` gets the path
/// written.
void exportPlots(QWidget* parent, const ui::WrenchPlot& plot, QSettings* settings, const QString& sessionName,
                 const std::function<void(const QString&)>& log, const std::function<void(const QString&)>& done);

}  // namespace ctr::gui
