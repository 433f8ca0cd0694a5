// ctrsense: the operator GUI. Starts on the simulated robot (no hardware needed).
#include <QApplication>
#include <QCommandLineParser>
#include <QTimer>
#include <cstdio>

#include "main_window.h"
#include "run_stats.h"
#include "view3d/backbone_view.h"

int main(int argc, char** argv) {
    // VTK-IN-QT6.md step 1: the default surface format before the QApplication exists.
    ctr::ui::BackboneView::setDefaultSurfaceFormat();

    ctr::gui::ProfiledApplication app(argc, argv);
    QApplication::setOrganizationName("ctrsense");
    QApplication::setApplicationName("ctrsense");
    QApplication::setApplicationVersion(CTRSENSE_VERSION);

    QCommandLineParser parser;
    parser.setApplicationDescription(
        "Live shape estimation for concentric tube continuum robots from a base F/T sensor.");
    parser.addHelpOption();
    parser.addVersionOption();
    const QCommandLineOption demo("demo", "Start on the simulated robot (the default source).");
    const QCommandLineOption robot("robot", "Robot description (JSON).", "FILE");
    const QCommandLineOption rate("rate", "Simulated sensor rate in Hz (1..8000).", "HZ");
    const QCommandLineOption quiet("no-noise", "Simulated sensor without noise, bias, coupling.");
    const QCommandLineOption bench(
        "benchmark", "Run SECONDS, print one JSON line of measurements, exit (8 kHz default).",
        "SECONDS");
    const QCommandLineOption settings("settings", "Use this INI file instead of the user's settings.",
                                      "FILE");
    const QCommandLineOption screenshot(
        "screenshot", "After 2 s, save the window to FILE (PNG) and exit.", "FILE");
    parser.addOptions({demo, robot, rate, quiet, bench, settings, screenshot});
    parser.process(app);

    ctr::gui::MainWindowOptions options;
    options.robotPath = parser.value(robot);
    options.settingsPath = parser.value(settings);
    options.realisticNoise = !parser.isSet(quiet);
    const bool benchmark = parser.isSet(bench);
    options.sampleRateHz = benchmark ? 8000 : 1000;
    if (parser.isSet(rate)) {
        bool ok = false;
        const double r = parser.value(rate).toDouble(&ok);
        if (!ok || r < 1 || r > 8000) {
            std::fprintf(stderr, "ctrsense: --rate must be a number in 1..8000 Hz, got '%s'\n",
                         qPrintable(parser.value(rate)));
            return 2;
        }
        options.sampleRateHz = r;
    }
    double seconds = 0;
    if (benchmark) {
        bool ok = false;
        seconds = parser.value(bench).toDouble(&ok);
        if (!ok || seconds <= 0) {
            std::fprintf(stderr, "ctrsense: --benchmark needs a positive number of seconds\n");
            return 2;
        }
        options.restoreSettings = false;
    }

    ctr::gui::MainWindow window(options);
    window.show();

    if (parser.isSet(screenshot)) {
        const QString path = parser.value(screenshot);
        QTimer::singleShot(2000, &window, [&window, path] {
            const bool ok = window.grab().save(path);
            std::fprintf(ok ? stdout : stderr, "%s %s\n", ok ? "saved" : "cannot save",
                         qPrintable(path));
            QApplication::exit(ok ? 0 : 1);
        });
    }

    ctr::gui::GuiBlockMonitor monitor(5);
    ctr::gui::RunStats stats;
    if (benchmark) {
        // Measure from 1 s in (start-up, first solves and shader compilation excluded).
        QTimer::singleShot(1000, &window, [&] {
            window.clearFrameStats();
            stats.rssStartMb = ctr::gui::residentMegabytes();
            monitor.start();
            app.startProfiling();
        });
        QTimer::singleShot(static_cast<int>((1.0 + seconds) * 1000), &window, [&] {
            monitor.stop();
            app.stopProfiling();
            const ctr::Snapshot& s = window.latestSnapshot();
            stats.samples = s.samples;
            stats.estimates = s.estimates;
            stats.skipped = s.skipped;
            stats.failed = s.failed;
            stats.plotDropped = s.plotDropped;
            stats.seconds = seconds;
            stats.frames = window.frameCount();
            stats.latencyMs = window.latenciesMs();
            stats.maxGuiBlockMs = monitor.maxBlockMs();
            stats.guiBlocksOver50Ms = monitor.blocksOver50Ms();
            stats.longestEventMs = app.longestEventMs();
            stats.longestEvent = app.longestEvent();
            // The slow events on stderr (the JSON line on stdout stays one line).
            for (const std::string& e : app.slowEvents())
                std::fprintf(stderr, "ctrsense: slow GUI event %s\n", e.c_str());
            for (const std::string& line : app.summary(20))
                std::fprintf(stderr, "ctrsense: GUI events  %s\n", line.c_str());
            stats.rssEndMb = ctr::gui::residentMegabytes();
            stats.sampleRateHz = options.sampleRateHz;
            std::printf("%s\n", stats.toJson().c_str());
            std::fflush(stdout);
            QApplication::exit(0);
        });
    }
    return QApplication::exec();
}
