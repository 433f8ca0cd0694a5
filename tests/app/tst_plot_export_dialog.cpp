// File > Export > Plots (issue 12, app/gui/plot_export_dialog.h), offscreen: the export is what
// the live plot shows (its window, data and ranges) at the chosen size and format; the size,
// the choices and the folder are remembered in the window's settings; the default name carries
// the session's name; a failed write leaves no file and says why.
#include <QApplication>
#include <QComboBox>
#include <QFileInfo>
#include <QImage>
#include <QMenu>
#include <QMenuBar>
#include <QSettings>
#include <QSpinBox>
#include <QSvgRenderer>
#include <QTemporaryDir>
#include <QTest>
#include <cmath>
#include <numbers>

#include "export/plot_export.h"
#include "plot_export_dialog.h"
#include "widgets/wrench_plot.h"

using namespace ctr;
using namespace ctr::gui;
using ctr::ui::WrenchPlot;
using ctr::ui::WrenchPlotKind;

namespace {

void feed(WrenchPlot& plot, double seconds) {
    for (int i = 0; i <= static_cast<int>(seconds * 1000); ++i) {
        const double t = i / 1000.0;
        Wrench raw, filtered;
        filtered.force = Vec3(0.5 * std::sin(2 * std::numbers::pi * t), 0.2, -0.3);
        filtered.moment = Vec3(0.01, -0.02 * std::cos(2 * std::numbers::pi * t), 0.005);
        raw.force = filtered.force + Vec3(0.05, 0, 0) * std::sin(2 * std::numbers::pi * 90 * t);
        raw.moment = filtered.moment;
        plot.append(t, raw, filtered);
    }
}

}  // namespace

class TestPlotExportDialog : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void cleanupTestCase() { delete m_plot; }
    void exportsWhatThePlotShows();
    void remembersSizeChoicesAndFolder();
    void badSettingsTakeTheDefaults();
    void failedWriteLeavesNoFile();

private:
    QTemporaryDir m_tmp;
    WrenchPlot* m_plot = nullptr;
};

void TestPlotExportDialog::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_plot = new WrenchPlot(nullptr, 20000);
    m_plot->resize(900, 500);
    m_plot->setTimeWindow(5.0);
    feed(*m_plot, 8.0);
    m_plot->setPaused(true);
    m_plot->setFixedRange(WrenchPlot::Plot::Forces, -0.8, 0.8);
    // Paint once, as the screen does: the autoscaled moments range is the one shown.
    m_plot->canvas()->grab();
}

void TestPlotExportDialog::exportsWhatThePlotShows() {
    QSettings settings(m_tmp.filePath("a.ini"), QSettings::IniFormat);
    PlotExportDialog dialog(*m_plot, &settings, "run1");
    QCOMPARE(dialog.imageSize(), PlotExportDialog::kDefaultSize);
    QCOMPARE(dialog.format(), QString("png"));
    QCOMPARE(dialog.plots().size(), std::size_t{2});
    QVERIFY2(QFileInfo(dialog.defaultPath()).fileName().startsWith("run1_plots_"), qPrintable(dialog.defaultPath()));
    QVERIFY(dialog.defaultPath().endsWith(".png"));

    dialog.setChoices({WrenchPlotKind::Moments}, "svg", QSize(800, 400));
    QVERIFY(dialog.defaultPath().endsWith(".svg"));
    const QString svg = m_tmp.filePath("m.svg");
    QString error;
    QVERIFY2(dialog.exportTo(svg, &error), qPrintable(error));
    QSvgRenderer renderer(svg);
    QVERIFY(renderer.isValid());
    QCOMPARE(renderer.viewBoxF(), QRectF(0, 0, 800, 400));

    // The export is the plot's figure: its visible window [3, 8] s and its ranges.
    const ui::WrenchFigure f = m_plot->exportFigure(QSize(800, 400), {WrenchPlotKind::Moments});
    QCOMPARE(f.view.t0, 3.0);
    QCOMPARE(f.view.t1, 8.0);
    QCOMPARE(f.samples, std::size_t{5001});
    QCOMPARE(f.view.range[0].lo, -0.8);
    QCOMPARE(f.view.range[1].lo, m_plot->valueRange(WrenchPlot::Plot::Moments).lo);
    QCOMPARE(f.view.range[1].hi, m_plot->valueRange(WrenchPlot::Plot::Moments).hi);
    QFile file(svg);
    QVERIFY(file.open(QIODevice::ReadOnly));
    QCOMPARE(file.readAll(), ui::wrenchFigureSvg(f));

    dialog.setChoices({WrenchPlotKind::Forces, WrenchPlotKind::Moments}, "png", QSize(1000, 640));
    const QString png = m_tmp.filePath("all.png");
    QVERIFY2(dialog.exportTo(png, &error), qPrintable(error));
    const QImage image(png);
    QCOMPARE(image.size(), QSize(1000, 640));
    QCOMPARE(image.convertToFormat(QImage::Format_RGB32),
             ui::renderWrenchFigure(m_plot->exportFigure(QSize(1000, 640))));
}

void TestPlotExportDialog::remembersSizeChoicesAndFolder() {
    const QString ini = m_tmp.filePath("b.ini");
    {
        QSettings settings(ini, QSettings::IniFormat);
        PlotExportDialog dialog(*m_plot, &settings, {});
        dialog.setChoices({WrenchPlotKind::Forces}, "svg", QSize(720, 360));
        QVERIFY(QDir().mkpath(m_tmp.filePath("figures")));
        QString error;
        QVERIFY2(dialog.exportTo(m_tmp.filePath("figures/f.svg"), &error), qPrintable(error));
    }
    QSettings settings(ini, QSettings::IniFormat);
    QCOMPARE(settings.value("export/plots/width").toInt(), 720);
    PlotExportDialog again(*m_plot, &settings, {});
    QCOMPARE(again.imageSize(), QSize(720, 360));
    QCOMPARE(again.format(), QString("svg"));
    QVERIFY(again.plots() == std::vector<WrenchPlotKind>{WrenchPlotKind::Forces});
    const QFileInfo def(again.defaultPath());
    QCOMPARE(def.absolutePath(), QFileInfo(m_tmp.filePath("figures")).absoluteFilePath());
    QVERIFY2(def.fileName().startsWith("ctrsense_plots_"), qPrintable(def.fileName()));
}

void TestPlotExportDialog::badSettingsTakeTheDefaults() {
    QSettings settings(m_tmp.filePath("c.ini"), QSettings::IniFormat);
    settings.setValue("export/plots/width", "wide");
    settings.setValue("export/plots/height", 99999);
    settings.setValue("export/plots/format", "gif");
    settings.setValue("export/plots/folder", m_tmp.filePath("gone"));
    PlotExportDialog dialog(*m_plot, &settings, {});
    QCOMPARE(dialog.imageSize(), PlotExportDialog::kDefaultSize);
    QCOMPARE(dialog.format(), QString("png"));
    QCOMPARE(QFileInfo(dialog.defaultPath()).absolutePath(), QDir::homePath());
}

void TestPlotExportDialog::failedWriteLeavesNoFile() {
    QSettings settings(m_tmp.filePath("d.ini"), QSettings::IniFormat);
    PlotExportDialog dialog(*m_plot, &settings, {});
    const QString missing = m_tmp.filePath("nowhere/p.png");
    QString error;
    QVERIFY(!dialog.exportTo(missing, &error));
    QVERIFY2(error.startsWith(missing + ": ") && error.contains("does not exist"), qPrintable(error));
    QVERIFY(!QFileInfo::exists(missing));
    // Nothing remembered from a failure.
    QVERIFY(!settings.contains("export/plots/folder"));
}

QTEST_MAIN(TestPlotExportDialog)
#include "tst_plot_export_dialog.moc"
