// ctrsense: the operator GUI. Starts on the simulated robot (no hardware needed).
#include <QApplication>
#include <QCommandLineParser>
#include <QFile>
#include <QFileInfo>
#include <QImageWriter>
#include <QTimer>
#include <algorithm>
#include <cstdio>
#include <malloc.h>
#include <thread>

#include "gui_settings.h"
#include "ctr/devices/rig.h"
#include "ctr/session.h"
#include "main_window.h"
#include "run_stats.h"
#include "view3d/backbone_view.h"

namespace {

/// Outside text in a message: quoted, escaped, cut (ctr::quoteExcerpt).
using ctr::gui::quoteExcerpt;

/// Exit code 2 (usage), one line on stderr.
int usageError(const QString& message) {
    std::fprintf(stderr, "ctrsense: %s (see 'ctrsense --help')\n", qPrintable(message));
    return 2;
}

/// Exit code 1 (a file or the run failed), one line on stderr.
int runtimeError(const QString& message) {
    std::fprintf(stderr, "ctrsense: %s\n", qPrintable(message));
    return 1;
}

/// An option's name as typed on the command line: "--rate", "-h".
QString dashed(const QString& name) { return (name.size() > 1 ? "--" : "-") + name; }

/// Why QCommandLineParser::parse failed, in ctrsense-cli's words, naming the option: an
/// unknown option, a value missing after the last option, a value given to a switch.
QString usageProblem(const QCommandLineParser& parser, const QList<QCommandLineOption>& ours,
                     const QStringList& args) {
    if (!parser.unknownOptionNames().isEmpty()) {
        const QString name = parser.unknownOptionNames().first();
        // Quote it as typed (one dash or two), found among the arguments.
        for (const QString& a : args.mid(1)) {
            if (a == "--") break;
            QString bare = a;
            while (bare.startsWith('-')) bare.remove(0, 1);
            if (a.startsWith('-') && bare.section('=', 0, 0) == name)
                return "unknown option " + quoteExcerpt(a.section('=', 0, 0));
        }
        return "unknown option " + quoteExcerpt(dashed(name));
    }
    for (const QCommandLineOption& o : ours) {
        for (const QString& name : o.names()) {
            const bool takesValue = !o.valueName().isEmpty();
            if (takesValue && args.size() > 1 && args.last() == dashed(name))
                return "option " + dashed(name) + " needs a value";
            for (const QString& a : args)
                if (!takesValue && a.startsWith(dashed(name) + "="))
                    return "option " + dashed(name) + " takes no value";
        }
    }
    return parser.errorText();  // Qt's own sentence, naming the argument
}

/// The first option given more than once ("--rate"), empty if none: `--rate 100 --rate 200`
/// is refused rather than one value silently winning (QCommandLineParser keeps both).
QString repeatedOption(const QCommandLineParser& parser) {
    QStringList seen;
    for (const QString& name : parser.optionNames()) {
        if (seen.contains(name)) return dashed(name);
        seen << name;
    }
    return {};
}

/// Why a screenshot could not be written to `path`, checked before the window starts (empty
/// when it can): the name must end in .png (the file is a PNG), its directory must exist and
/// be writable, and the path must not be a directory.
QString screenshotProblem(const QString& path) {
    const QFileInfo file(path);
    if (file.isDir()) return path + ": is a directory";
    if (file.suffix().compare("png", Qt::CaseInsensitive) != 0)
        return path + ": the screenshot is a PNG image; the name must end in .png";
    const QFileInfo dir(file.absolutePath());
    if (!dir.exists()) return path + ": directory " + dir.filePath() + " does not exist";
    if (!dir.isDir()) return path + ": " + dir.filePath() + " is not a directory";
    if (!dir.isWritable()) return path + ": directory " + dir.filePath() + " is not writable";
    if (file.exists() && !file.isWritable()) return path + ": the file is not writable";
    return {};
}

/// Writes `image` as PNG; empty on success, else "<path>: <reason>".
QString saveScreenshot(const QImage& image, const QString& path) {
    if (image.isNull()) return path + ": the window could not be grabbed";
    QImageWriter writer(path, "png");
    if (!writer.write(image)) return path + ": " + writer.errorString();
    return {};
}

}  // namespace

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
        "Live shape estimation for concentric tube continuum robots from a base F/T sensor.\n"
        "Exit codes: 0 ok, 1 runtime error (files), 2 usage error.");
    const QCommandLineOption help = parser.addHelpOption();
    const QCommandLineOption version = parser.addVersionOption();
    const QCommandLineOption demo("demo", "Start on the simulated robot (the default source).");
    const QCommandLineOption robot("robot", "Robot description (JSON).", "FILE");
    const QCommandLineOption rate("rate", "Simulated sensor rate in Hz (1..8000).", "HZ");
    const QCommandLineOption rigOption(
        "rig", "Run the rig FILE: its robot and devices (docs/rig-format.md).", "FILE");
    const QCommandLineOption sourceOption(
        "source", "Run one device URI in every role (e.g. sim://?rate_hz=8000).", "URI");
    const QCommandLineOption sessionOption(
        "session", "Review the recorded session DIR (docs/session-format.md): replay, timeline.", "DIR");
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
    const QList<QCommandLineOption> ours = {demo,     robot,      rate,        quiet,
                                            bench,    settings,   screenshot,  presentation,
                                            rigOption, sourceOption, sessionOption};
    parser.addOptions(ours);
    // parse(), not process(): process() prints Qt's own message and exits 1 on a usage error;
    // ctrsense, like ctrsense-cli, exits 2 with one line naming the option.
    if (!parser.parse(QCoreApplication::arguments()))
        return usageError(usageProblem(parser, ours, QCoreApplication::arguments()));
    if (const QString twice = repeatedOption(parser); !twice.isEmpty())
        return usageError("option " + twice + " is given twice");
    if (!parser.positionalArguments().isEmpty())
        return usageError("unexpected argument " + quoteExcerpt(parser.positionalArguments().first()));
    if (parser.isSet(help)) parser.showHelp(0);  // both exit
    if (parser.isSet(version)) parser.showVersion();
    if (parser.isSet(rigOption) && parser.isSet(sourceOption))
        return usageError("--rig and --source cannot be combined (a rig names its devices)");
    if (parser.isSet(sessionOption) && (parser.isSet(rigOption) || parser.isSet(sourceOption)))
        return usageError("--session cannot be combined with --rig or --source (a session is replayed)");
    if (parser.isSet(sessionOption) && parser.value(sessionOption).isEmpty())
        return usageError("--session needs a session folder");
    if (parser.isSet(sourceOption) && parser.value(sourceOption).isEmpty())
        return usageError("--source needs a device URI");
    for (const QCommandLineOption* o : {&robot, &settings, &screenshot, &rigOption}) {
        if (parser.isSet(*o) && parser.value(*o).isEmpty())
            return usageError("--" + o->names().first() + " needs a file name");
    }
    const QString mode = parser.value(presentation).toLower();
    if (mode != "auto" && mode != "gl" && mode != "image") {
        std::fprintf(stderr, "ctrsense: --view-presentation must be gl, image or auto, got %s\n",
                     qPrintable(quoteExcerpt(parser.value(presentation))));
        return 2;
    }
    ctr::gui::MainWindowOptions options;
    options.settingsPath = parser.value(settings);
    options.realisticNoise = !parser.isSet(quiet);
    const bool benchmark = parser.isSet(bench);
    options.sampleRateHz = benchmark ? 8000 : 1000;
    if (parser.isSet(rate)) {
        bool ok = false;
        const double r = parser.value(rate).toDouble(&ok);
        if (!ok || !(r >= 1 && r <= 8000)) {  // written so that NaN fails
            std::fprintf(stderr, "ctrsense: --rate must be a number in 1..8000 Hz, got %s\n",
                         qPrintable(quoteExcerpt(parser.value(rate))));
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

    // Files, before any window: a bad one is the user's error and exits 1 with the reason, as
    // ctrsense-cli does (a robot that silently became the example would estimate the wrong
    // robot).
    const QString screenshotPath = parser.value(screenshot);
    if (parser.isSet(screenshot)) {
        if (const QString problem = screenshotProblem(screenshotPath); !problem.isEmpty())
            return runtimeError(problem);
    }
    const QString settingsFile =
        options.settingsPath.isEmpty() ? ctr::gui::userSettingsPath() : options.settingsPath;
    if (const QString problem = ctr::gui::settingsFileProblem(settingsFile); !problem.isEmpty())
        return runtimeError("settings " + problem);
    if (parser.isSet(robot)) {
        options.robotPath = parser.value(robot);
        try {
            options.robot = ctr::loadRobotFile(QFile::encodeName(options.robotPath).toStdString());
        } catch (const std::exception& e) {  // RobotError: "<file>: <field>: <reason>"
            return runtimeError(QString::fromLocal8Bit(e.what()));
        }
    }
    if (parser.isSet(rigOption)) {
        // A bad rig file, or the robot it names, exits 1 with the reason; a device it names that
        // cannot be made or started is reported in the window, which runs the rest.
        options.rigPath = parser.value(rigOption);
        try {
            options.rig = ctr::devices::loadRigFile(options.rigPath);
            if (!options.robot && !options.rig->robot.isEmpty()) {
                options.robotPath = options.rig->robotPath(options.rigPath);
                options.robot =
                    ctr::loadRobotFile(QFile::encodeName(options.robotPath).toStdString());
            }
        } catch (const std::exception& e) {
            return runtimeError(QString::fromLocal8Bit(e.what()));
        }
    }
    options.sourceUri = parser.value(sourceOption);
    if (parser.isSet(sessionOption)) {
        // Not a session, or a bad session.json: exit 1 with the reason, before any window.
        options.sessionPath = parser.value(sessionOption);
        try {
            ctr::session::Session s(QFile::encodeName(options.sessionPath).toStdString());
        } catch (const std::exception& e) {
            return runtimeError(QString::fromLocal8Bit(e.what()));
        }
    }
    // BackboneView::defaultPresentation() reads it; auto leaves the environment's choice.
    if (mode != "auto") qputenv("CTRSENSE_3D_PRESENTATION", mode.toLatin1());

    ctr::gui::MainWindow window(options);
    window.show();

    if (parser.isSet(screenshot)) {
        QTimer::singleShot(2000, &window, [&window, screenshotPath] {
            const QString problem = saveScreenshot(window.grab().toImage(), screenshotPath);
            if (problem.isEmpty())
                std::printf("saved %s\n", qPrintable(screenshotPath));
            else
                std::fprintf(stderr, "ctrsense: %s\n", qPrintable(problem));
            std::fflush(stdout);
            QApplication::exit(problem.isEmpty() ? 0 : 1);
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
