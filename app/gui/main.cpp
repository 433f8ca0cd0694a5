// ctrsense: the operator GUI. Starts on the simulated robot (no hardware needed).
#include <QApplication>
#include <QCommandLineParser>
#include <QTimer>
#include <cstdio>
#include <malloc.h>
#include <algorithm>
#include <thread>

#include "main_window.h"
#include "run_stats.h"
#include "view3d/backbone_view.h"

int main(int argc, char** argv) {
    // Every frame, Mesa and VTK allocate and free buffers of a few MB (vertex data, software
    // OpenGL's scratch). glibc would map each anew and hand it back on free: ~450 fresh-page
    // faults per frame on the GUI thread (perf stat). Keep freed memory for reuse instead; the
    // heap settles at its working size (RSS stays flat, see --benchmark).
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    // Software OpenGL (Mesa's llvmpipe) starts a rasterizer thread per core, and a frame waits
    // for its slowest rasterizer: on a machine of two cores the estimator and device threads
    // preempt them, and the GUI thread waits. There, rasterize on the GUI thread itself (0);
    // with more cores, give llvmpipe half of them. A value already set wins; hardware drivers
    // ignore the variable. Measured on two cores, 10 minutes at 8 kHz: GUI blocks over 25 ms
    // 22 times with one rasterizer thread, 3 times with none.
    if (qEnvironmentVariableIsEmpty("LP_NUM_THREADS")) {
        const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
        qputenv("LP_NUM_THREADS", QByteArray::number(cores <= 2 ? 0u : cores / 2));
    }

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
    const QCommandLineOption presentation(
        "view-presentation",
        "How the 3D view reaches the screen: gl (an OpenGL widget, for hardware OpenGL), image "
        "(rendered offscreen, for software OpenGL) or auto (by the OpenGL renderer; the default).",
        "MODE", "auto");
    parser.addOptions({demo, robot, rate, quiet, bench, settings, screenshot, presentation});
    parser.process(app);
    const QString mode = parser.value(presentation).toLower();
    if (mode != "auto" && mode != "gl" && mode != "image") {
        std::fprintf(stderr, "ctrsense: --view-presentation must be gl, image or auto, got '%s'\n",
                     qPrintable(parser.value(presentation)));
        return 2;
    }
    // BackboneView::defaultPresentation() reads it; auto leaves the environment's choice.
    if (mode != "auto") qputenv("CTRSENSE_3D_PRESENTATION", mode.toLatin1());

    ctr::gui::MainWindowOptions options;
    options.robotPath = parser.value(robot);
    options.settingsPath = parser.value(settings);
    options.realisticNoise = !parser.isSet(quiet);
    const bool benchmark = parser.isSet(bench);
    options.sampleRateHz = benchmark ? 8000 : 1000;
    if (parser.isSet(rate)) {
        bool ok = false;
        const double r = parser.value(rate).toDouble(&ok);
        if (!ok || !(r >= 1 && r <= 8000)) {  // written so that NaN fails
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
        // Finite and short enough for the millisecond timers (NaN and inf fail here too).
        if (!ok || !(seconds > 0 && seconds <= 1e6)) {
            std::fprintf(stderr, "ctrsense: --benchmark needs a positive number of seconds (at most 1e6)\n");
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
    std::vector<std::string> blocks;  // what ran while the GUI was blocked over 25 ms
    QObject::connect(&monitor, &ctr::gui::GuiBlockMonitor::blocked, &app,
                     [&](std::int64_t from, std::int64_t to, double lateMs, double cpuMs,
                         int preemptions) {
                         if (blocks.size() >= 100) return;
                         char head[128];
                         std::snprintf(head, sizeof head,
                                       "%.1f ms late (GUI thread CPU %.1f ms, preempted %d x): ",
                                       lateMs, cpuMs, preemptions);
                         blocks.push_back(head + app.eventsBetween(from, to));
                     });
    if (benchmark) {
        // Measure from 1 s in (start-up, first solves and shader compilation excluded).
        QTimer::singleShot(1000, &window, [&] {
            window.clearFrameStats();
            stats.rssStartMb = ctr::gui::residentMegabytes();
            monitor.start();
            app.startProfiling();
        });
        QTimer::singleShot(static_cast<int>((1.0 + seconds / 2) * 1000), &window,
                           [&] { stats.rssHalfMb = ctr::gui::residentMegabytes(); });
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
            for (const std::string& b : blocks)
                std::fprintf(stderr, "ctrsense: GUI blocked %s\n", b.c_str());
            std::fprintf(stderr, "ctrsense: longest time between two GUI events %.1f ms\n",
                         app.longestGapMs());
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
