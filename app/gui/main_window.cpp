#include "main_window.h"

#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QDateTime>
#include <QDir>
#include <QFileInfo>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QHeaderView>
#include <QPushButton>
#include <QShortcut>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QToolBar>
#include <QFile>
#include <QFileDialog>
#include <QJsonObject>
#include <QLabel>
#include <QListWidget>
#include <QMenuBar>
#include <QPalette>
#include <QProgressBar>
#include <QHBoxLayout>
#include <QSettings>
#include <QStandardPaths>
#include <QStatusBar>
#include <QStorageInfo>
#include <QStyleFactory>
#include <QUrl>
#include <QUrlQuery>

#include <atomic>
#include <stdexcept>
#include <thread>

#include "ctr/devices/device.h"
#include "ctr/devices/device_factory.h"
#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/drive.h"
#include "common/status_text.h"
#include "device_settings_form.h"
#include "estimator_worker.h"
#include "rig_runner.h"
#include "session_recorder.h"
#include "gui_settings.h"
#include "run_stats.h"
#include "session_evaluation.h"
#include "view3d/backbone_view.h"
#include "widgets/estimator_settings.h"
#include "widgets/robot_editor.h"
#include "widgets/session_timeline.h"
#include "widgets/tube_controls.h"
#include "widgets/wrench_plot.h"
#include "sweep_dialog.h"
#include "plot_export_dialog.h"  // issue 12: File > Export > Plots
#include "export_dialogs.h"  // issue 12: File > Export

// Q_INIT_RESOURCE must be used outside any namespace; the resources live in a static library, so
// nothing would pull them into the executable otherwise.
static void initCtrsenseResources() { Q_INIT_RESOURCE(ctrsense); }

namespace ctr::gui {

namespace {

/// The bundled example robot, compiled into the program (resources/ctrsense.qrc), so the app
/// starts on the simulated robot with no file anywhere.
Robot bundledRobot() {
    initCtrsenseResources();
    QFile f(":/robots/robot-paper-two-tube.json");
    f.open(QIODevice::ReadOnly);
    return parseRobotJson(f.readAll().toStdString(), "bundled robot-paper-two-tube.json");
}

std::unique_ptr<QSettings> openSettings(const QString& path) {
    return std::make_unique<QSettings>(path, QSettings::IniFormat);
}

pipeline::WorkerSettings workerSettings(const ui::EstimatorSettings& s, double sampleRateHz) {
    pipeline::WorkerSettings w;
    w.estimator = s.estimator;
    w.model = s.model;
    w.filterOn = s.filterOn;
    w.filterOrder = s.filterOrder;
    w.filterCutoffHz = s.filterCutoffHz;
    w.sampleRateHz = sampleRateHz;
    return w;
}

}  // namespace

MainWindow::MainWindow(const MainWindowOptions& options, QWidget* parent)
    : QMainWindow(parent), m_options(options), m_registry(std::make_unique<devices::DeviceRegistry>()) {
    setWindowTitle("ctrsense");
    // The settings file, opened once (main refuses a bad one before the window exists; here it
    // is only not used).
    QStringList early;
    const QString settingsPath =
        options.settingsPath.isEmpty() ? userSettingsPath() : options.settingsPath;
    if (const QString problem = settingsFileProblem(settingsPath); problem.isEmpty())
        m_settings = openSettings(settingsPath);
    else
        early << "settings: " + problem + "; settings are neither read nor saved";
    GuiSettings restored;
    if (m_settings && options.restoreSettings) {
        GuiSettingsRead read = readGuiSettings(*m_settings);
        restored = std::move(read.settings);
        early << read.messages;
    }

    // The robot: the one main loaded, else a file, else the bundled example (parsed only then).
    QString path = options.robotPath;
    if (options.robot) {
        m_robot = *options.robot;
        m_robotPath = path;
    } else {
        if (path.isEmpty() && options.restoreSettings) path = restored.robotPath;
        bool loaded = false;
        if (!path.isEmpty()) {
            try {
                m_robot = loadRobotFile(QFile::encodeName(path).toStdString());
                m_robotPath = path;
                loaded = true;
            } catch (const RobotError& e) {
                early << "robot: " + QString::fromLocal8Bit(e.what()) + " (using the bundled example)";
            }
        }
        if (!loaded) m_robot = bundledRobot();
    }
    buildUi();
    buildMenus();
    if (options.restoreSettings) applySettings(restored);
    m_registry->scanDefaultPaths();
    for (const QString& e : m_registry->errors()) addMessage("plugin: " + e);
    if (!m_view->isPlaceholder())
        addMessage(QString("3D view: OpenGL renderer \"%1\", %2")
                       .arg(ui::BackboneView::openGLRenderer(),
                            m_view->presentation() == ui::BackboneView::Presentation::Image
                                ? "software: drawn offscreen and shown as an image"
                                : "drawn in an OpenGL widget"));
    for (const QString& m : early) addMessage(m);
    if (!options.sessionPath.isEmpty()) {
        // Indexed first if need be: the replay then starts when the index is complete.
        QString error;
        bool pending = false;
        if (!beginSession(options.sessionPath, &error, &pending)) addMessage("session: " + error);
    }
    startPipeline();
    m_frameTimer.setTimerType(Qt::PreciseTimer);
    m_frameTimer.setInterval(FramePacer::kMinIntervalMs);  // up to ~60 Hz; paced in onFrame
    connect(&m_frameTimer, &QTimer::timeout, this, &MainWindow::onFrame);
    m_frameTimer.start();
}

MainWindow::~MainWindow() {
    m_indexing.reset();  // cancels and joins a session's background indexing
    stopPipeline();
}

void MainWindow::buildUi() {
    m_view = new ui::BackboneView(this);
    setCentralWidget(m_view);
    connect(m_view, &ui::BackboneView::frameRendered, this, &MainWindow::onViewRendered);

    auto dock = [this](const QString& title, const QString& name, QWidget* w, Qt::DockWidgetArea a) {
        auto* d = new QDockWidget(title, this);
        d->setObjectName(name);
        d->setWidget(w);
        addDockWidget(a, d);
        return d;
    };
    m_plot = new ui::WrenchPlot(this);
    dock("Wrench (sensor, base frame)", "dock.wrench", m_plot, Qt::BottomDockWidgetArea);
    m_timeline = new ui::SessionTimeline(this);
    m_timelineDock = dock("Session", "dock.timeline", m_timeline, Qt::BottomDockWidgetArea);
    m_timelineDock->hide();
    // The evaluation against markers follows the timeline's shared cursor; its plot seeks.
    m_markersPanel = new SessionEvaluationPanel(this);
    m_markersDock = dock("Markers", "dock.markers", m_markersPanel, Qt::BottomDockWidgetArea);
    m_markersDock->hide();
    connect(m_timeline, &ui::SessionTimeline::cursorMoved, m_markersPanel, &SessionEvaluationPanel::setCursorTime);
    connect(m_markersPanel, &SessionEvaluationPanel::seekRequested, m_timeline, &ui::SessionTimeline::seekRequested);
    connect(m_markersPanel, &SessionEvaluationPanel::showRequested, m_markersDock, &QDockWidget::show);
    m_controls = new ui::TubeControls(this);
    dock("Tubes", "dock.tubes", m_controls, Qt::RightDockWidgetArea);
    m_settingsWidget = new ui::EstimatorSettingsWidget(this);
    // The filter cutoff must stay below the source's Nyquist frequency (--rate 50: 25 Hz).
    m_settingsWidget->setSampleRateHz(m_options.sampleRateHz);
    dock("Estimator", "dock.estimator", m_settingsWidget, Qt::RightDockWidgetArea);
    m_editor = new ui::RobotEditor(this);
    auto* editorDock = dock("Robot", "dock.robot", m_editor, Qt::LeftDockWidgetArea);
    editorDock->hide();
    // The simulated robot's tip load: a hanging mass (the paper loaded 15 g and 25 g).
    // In a tool bar, not a dock: one more dock in the right column measurably halved the frame
    // rate under software OpenGL (41 -> 19 fps at 8 kHz; the dock layout's relayouts repaint
    // beside the GL view), a tool bar does not.
    QToolBar* simBar = addToolBar("Simulated robot");
    simBar->setObjectName("toolbar.simulator");
    simBar->addWidget(new QLabel(" Simulated robot, tip load: ", simBar));
    auto* tipMass = new QDoubleSpinBox(simBar);
    tipMass->setObjectName("simulator.tipMass");
    tipMass->setRange(0, 200);
    tipMass->setDecimals(1);
    tipMass->setSuffix(" g");
    tipMass->setToolTip("A mass hanging at the simulated robot's tip (weight along gravity)");
    simBar->addWidget(tipMass);
    connect(tipMass, qOverload<double>(&QDoubleSpinBox::valueChanged), this, [this](double grams) {
        // Only the simulator has a tip load to set (invokeMethod on another device: no-op).
        if (devices::Device* s = source(); s && s->kind() == "simulator")
            QMetaObject::invokeMethod(s, "setTipMass", Q_ARG(double, grams * 1e-3));
    });
    // The rig's devices: state, rate, drops, lost samples, last error, connect / disconnect.
    auto* devicesPanel = new QWidget(this);
    auto* devicesLayout = new QVBoxLayout(devicesPanel);
    devicesLayout->setContentsMargins(2, 2, 2, 2);
    m_devicesTable = new QTableWidget(0, 9, devicesPanel);
    m_devicesTable->setObjectName("devices.table");
    m_devicesTable->setHorizontalHeaderLabels({"Device", "Roles", "State", "Rate (Hz)", "Samples",
                                               "Drops", "Lost", "Last error", ""});
    m_devicesTable->verticalHeader()->hide();
    m_devicesTable->horizontalHeader()->setStretchLastSection(false);
    m_devicesTable->horizontalHeader()->setSectionResizeMode(7, QHeaderView::Stretch);
    // A row selected shows that device's settings form beside the table.
    m_devicesTable->setSelectionMode(QAbstractItemView::SingleSelection);
    m_devicesTable->setSelectionBehavior(QAbstractItemView::SelectRows);
    m_rigLabel = new QLabel(devicesPanel);
    m_rigLabel->setObjectName("devices.rig");
    devicesLayout->addWidget(m_devicesTable);
    devicesLayout->addWidget(m_rigLabel);
    m_deviceForm = new DeviceSettingsForm(this);
    auto* devicesSplit = new QSplitter(Qt::Horizontal, this);
    devicesSplit->addWidget(devicesPanel);
    devicesSplit->addWidget(m_deviceForm);
    devicesSplit->setStretchFactor(0, 3);
    devicesSplit->setStretchFactor(1, 2);
    connect(m_devicesTable, &QTableWidget::currentCellChanged, this,
            [this](int row, int, int, int) {
                if (row != m_deviceRow) showDeviceSettings(row);
            });
    connect(m_deviceForm, &DeviceSettingsForm::applyRequested, this,
            [this](const QString& uri) { applyDeviceUri(m_deviceRow, uri); });
    auto* devicesDock = dock("Devices", "dock.devices", devicesSplit, Qt::BottomDockWidgetArea);
    m_messages = new QListWidget(this);
    auto* messagesDock = dock("Messages", "dock.messages", m_messages, Qt::BottomDockWidgetArea);
    tabifyDockWidget(findChild<QDockWidget*>("dock.wrench"), messagesDock);
    tabifyDockWidget(findChild<QDockWidget*>("dock.wrench"), devicesDock);
    findChild<QDockWidget*>("dock.wrench")->raise();

    QVector<QColor> colors;
    for (int i = 0; i < m_robot.tubeCount(); ++i) colors.push_back(ui::BackboneView::tubeColor(i));
    m_controls->setTubeColors(colors);
    m_controls->setRobot(m_robot);
    m_controls->setConfiguration(Configuration::home(m_robot.tubeCount()));
    m_editor->setRobot(m_robot);
    m_view->setRobot(m_robot);

    connect(m_controls, &ui::TubeControls::configurationRequested, this,
            &MainWindow::requestSetpoint);
    // The drive: follow the sliders or go per move, and the emergency stop (Esc, anywhere in
    // the window, and a large button).
    QToolBar* driveBar = addToolBar("Drive");
    driveBar->setObjectName("toolbar.drive");
    m_followAction = driveBar->addAction("Follow sliders");
    m_followAction->setObjectName("drive.follow");
    m_followAction->setCheckable(true);
    m_followAction->setChecked(true);
    m_followAction->setToolTip("On: every slider change moves the drive. Off: move with Go.");
    m_goAction = driveBar->addAction("Go", this, &MainWindow::sendSetpoint);
    m_goAction->setObjectName("drive.go");
    m_goAction->setEnabled(false);
    connect(m_followAction, &QAction::toggled, this, [this](bool on) {
        m_goAction->setEnabled(!on && m_havePendingSetpoint);
        if (on && m_havePendingSetpoint) sendSetpoint();
    });
    auto* stop = new QPushButton("STOP (Esc)", driveBar);
    stop->setObjectName("drive.stop");
    stop->setStyleSheet("QPushButton { background: #c62828; color: white; font-weight: bold; "
                        "padding: 4px 18px; }");
    stop->setToolTip("Emergency stop: feed hold, then reset the drive");
    connect(stop, &QPushButton::clicked, this, &MainWindow::emergencyStop);
    driveBar->addWidget(stop);
    auto* esc = new QShortcut(QKeySequence(Qt::Key_Escape), this);
    esc->setContext(Qt::WindowShortcut);
    connect(esc, &QShortcut::activated, this, &MainWindow::emergencyStop);
    driveBar->addAction("Home", this, [this] {
        if (auto* d = qobject_cast<devices::DriveDevice*>(drive())) d->home();
    });
    driveBar->addAction("Unlock", this, [this] {
        if (auto* d = qobject_cast<devices::DriveDevice*>(drive())) d->unlock();
    });
    m_motionLabel = new QLabel(driveBar);
    m_motionLabel->setObjectName("drive.motion");
    driveBar->addWidget(m_motionLabel);
    connect(m_controls, &ui::TubeControls::configurationRefused, this, [this](const QString& why) {
        statusBar()->showMessage("Refused: " + why, 8000);
    });
    connect(m_settingsWidget, &ui::EstimatorSettingsWidget::settingsChanged, this,
            [this](const ui::EstimatorSettings& s) {
                // Rate 0: the filter follows the wrench device's own rate, as in startPipeline
                // (the --rate option is only the default simulator's; a rig's or a replaced
                // device's rate may differ, and the worker refuses a rate that disagrees).
                if (m_worker) m_worker->setSettings(workerSettings(s, 0.0));
            });
    connect(m_settingsWidget, &ui::EstimatorSettingsWidget::tareRequested, this, [this] {
        if (m_worker) m_worker->requestTare();
        statusBar()->showMessage("Taring: the next samples' mean becomes the new zero", 5000);
    });
    connect(m_editor, &ui::RobotEditor::robotChanged, this, [this](const Robot& r) {
        QString error;
        if (!setRobot(r, m_robotPath, &error)) statusBar()->showMessage(error, 8000);
    });

    m_rateLabel = new QLabel(this);
    m_latencyLabel = new QLabel(this);
    m_skipLabel = new QLabel(this);
    m_skipLabel->setObjectName("status.counters");
    m_sourceLabel = new QLabel(this);
    m_statusLabel = new QLabel(this);
    m_statusLabel->setObjectName("status.estimate");
    m_recordLabel = new QLabel(this);
    m_recordLabel->setObjectName("status.recording");
    for (QLabel* l : {m_recordLabel, m_sourceLabel, m_rateLabel, m_latencyLabel, m_skipLabel, m_statusLabel})
        statusBar()->addPermanentWidget(l);
    resize(1400, 900);
    // Most of the window for the 3D view: the side docks start narrow.
    resizeDocks({findChild<QDockWidget*>("dock.tubes")}, {440}, Qt::Horizontal);
    resizeDocks({findChild<QDockWidget*>("dock.wrench")}, {330}, Qt::Vertical);
}

void MainWindow::buildMenus() {
    QMenu* file = menuBar()->addMenu("&File");
    file->addAction("&Open robot...", QKeySequence::Open, this, &MainWindow::openRobot);
    file->addAction("Open &rig...", QKeySequence("Ctrl+Shift+O"), this, &MainWindow::openRigDialog);
    file->addAction("Open s&ession...", QKeySequence("Ctrl+E"), this, [this] {
        const QString dir = QFileDialog::getExistingDirectory(this, "Open session", sessionsFolder());
        if (dir.isEmpty()) return;
        QString error;
        if (!openSession(dir, &error)) addMessage("session: " + error);
    });
    m_recentMenu = file->addMenu("Recent sessions");
    m_recentMenu->setObjectName("file.recentSessions");
    updateRecentMenu();
    file->addAction("Save robot &as...", QKeySequence::SaveAs, this, &MainWindow::saveRobotAs);
    // issue 12: File > Export (the old "Save screenshot of the 3D view", Ctrl+P, is its 3D view)
    QMenu* exportMenu = file->addMenu("E&xport");
    exportMenu->setObjectName("file.export");
    exportMenu->addAction("&3D view...", QKeySequence("Ctrl+P"), this, &MainWindow::saveScreenshot)
        ->setObjectName("file.export.3d");
    exportMenu->addAction("&Whole window (PNG)...", this, [this] {
        const QString path = gui::exportWholeWindow(this, m_settings.get(), QFileInfo(m_sessionPath).fileName(),
                                                    [this](const QString& m) { addMessage(m); });
        if (!path.isEmpty()) statusBar()->showMessage("Saved " + path, 5000);
    })->setObjectName("file.export.window");
    // ---- File > Export (issue 12) > Plots...: what the wrench plot shows, PNG or SVG.
    {
        exportMenu->addAction("&Plots...", this, [this] {
            exportPlots(this, *m_plot, m_settings.get(),
                        m_sessionPath.isEmpty() ? QString() : QFileInfo(m_sessionPath).fileName(),
                        [this](const QString& message) { addMessage(message); },
                        [this](const QString& path) { statusBar()->showMessage("Saved " + path, 5000); });
        })->setObjectName("file.export.plots");
    }
    // ---- end File > Export > Plots
    file->addSeparator();
    m_recordAction = file->addAction("&Record");
    m_recordAction->setObjectName("file.record");
    m_recordAction->setShortcut(QKeySequence("Ctrl+R"));
    m_recordAction->setCheckable(true);
    m_recordAction->setToolTip("Record the live run as a session (Ctrl+R): every sample at the "
                               "sensor's rate, into a new folder of the sessions folder");
    connect(m_recordAction, &QAction::triggered, this, [this](bool on) {
        if (on) {
            QString error;
            if (!startRecording({}, &error)) addMessage("recording: " + error);
        } else {
            stopRecording();
        }
    });
    // The paper's sweep on the rig's drive (sweep_dialog.h, docs/sweep.md); window-modal.
    file->addAction("S&weep...", this, [this] {
        const auto* w = m_worker.get();
        SweepDialog::Context c{m_worker.get(), qobject_cast<devices::DriveDevice*>(drive()),
                               m_rig ? pipeline::sweepFollower(*m_rig) : nullptr, w ? w->robot() : m_robot,
                               m_rigSpec.driveLimits,
                               w ? pipeline::describeRun(*w, m_rig.get(), m_rigSpec.name.toStdString(),
                                                         QCoreApplication::applicationVersion().toStdString())
                                 : session::SessionInfo{},
                               sessionsFolder()};
        auto* d = new SweepDialog(std::move(c), this);
        d->setAttribute(Qt::WA_DeleteOnClose);
        d->show();
    })->setObjectName("file.sweep");
    file->addAction("Sessions &folder...", this, [this] {
        const QString dir = QFileDialog::getExistingDirectory(this, "Folder for new sessions", sessionsFolder());
        if (!dir.isEmpty()) setSessionsFolder(dir);
    });
    QToolBar* sessionBar = addToolBar("Session");
    sessionBar->setObjectName("toolbar.session");
    sessionBar->addAction(m_recordAction);
    file->addSeparator();
    file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);

    menuBar()->addMenu(m_markersPanel->menu());  // Session: markers, registration, correspondence
    QMenu* view = menuBar()->addMenu("&View");
    struct Preset {
        const char* name;
        ui::BackboneView::CameraPreset preset;
        const char* key;
    };
    // Ctrl+digit in the menu (plain digits belong to the spin boxes; the 3D view itself also
    // takes 1-4 and R while it has the focus).
    for (const Preset& p : {Preset{"&Iso", ui::BackboneView::CameraPreset::Iso, "Ctrl+1"},
                            Preset{"&Front", ui::BackboneView::CameraPreset::Front, "Ctrl+2"},
                            Preset{"&Side", ui::BackboneView::CameraPreset::Side, "Ctrl+3"},
                            Preset{"&Top", ui::BackboneView::CameraPreset::Top, "Ctrl+4"}}) {
        const auto preset = p.preset;
        view->addAction(QString("Camera: ") + p.name, QKeySequence(p.key), this,
                        [this, preset] { m_view->setCameraPreset(preset); });
    }
    view->addAction("&Reset view", QKeySequence("Ctrl+0"), this, [this] { m_view->resetView(); });
    view->addSeparator();
    struct OverlayItem {
        const char* name;
        ui::BackboneView::Overlay overlay;
        const char* key;
    };
    for (const OverlayItem& o :
         {OverlayItem{"Cosserat estimate", ui::BackboneView::Overlay::Cosserat, "overlay/cosserat"},
          OverlayItem{"Comparison estimate (re-estimated)", ui::BackboneView::Overlay::Comparison,
                      "overlay/comparison"},
          OverlayItem{"True shape (simulator)", ui::BackboneView::Overlay::Truth, "overlay/truth"},
          OverlayItem{"Markers and errors", ui::BackboneView::Overlay::Markers, "overlay/markers"},
          OverlayItem{"Tip frame", ui::BackboneView::Overlay::TipFrame, "overlay/tip"}}) {
        QAction* a = view->addAction(o.name);
        a->setCheckable(true);
        a->setChecked(m_view->overlayVisible(o.overlay));
        a->setObjectName(o.key);
        const auto overlay = o.overlay;
        connect(a, &QAction::toggled, this, [this, overlay](bool on) {
            m_view->setOverlayVisible(overlay, on);
        });
    }
    view->addSeparator();
    QAction* dark = view->addAction("&Dark theme");
    dark->setObjectName("theme/dark");
    dark->setCheckable(true);
    connect(dark, &QAction::toggled, this, &MainWindow::applyTheme);
    view->addSeparator();
    for (QDockWidget* d : findChildren<QDockWidget*>()) view->addAction(d->toggleViewAction());
}

void MainWindow::applyTheme(bool dark) {
    m_dark = dark;
    qApp->setStyle(QStyleFactory::create("Fusion"));
    if (!dark) {
        qApp->setPalette(qApp->style()->standardPalette());
        return;
    }
    QPalette p;
    const QColor window(45, 45, 48), base(30, 30, 32), text(225, 225, 225), accent(42, 130, 218);
    p.setColor(QPalette::Window, window);
    p.setColor(QPalette::WindowText, text);
    p.setColor(QPalette::Base, base);
    p.setColor(QPalette::AlternateBase, window);
    p.setColor(QPalette::ToolTipBase, base);
    p.setColor(QPalette::ToolTipText, text);
    p.setColor(QPalette::Text, text);
    p.setColor(QPalette::Button, window);
    p.setColor(QPalette::ButtonText, text);
    p.setColor(QPalette::Highlight, accent);
    p.setColor(QPalette::HighlightedText, Qt::white);
    p.setColor(QPalette::Disabled, QPalette::Text, QColor(120, 120, 120));
    p.setColor(QPalette::Disabled, QPalette::ButtonText, QColor(120, 120, 120));
    qApp->setPalette(p);
}

void MainWindow::startPipeline() {
    // The rig: --rig's, or --source as a rig of one, or the simulated robot (today's default).
    if (m_options.rig) {
        m_rigSpec = *m_options.rig;
    } else {
        m_rigSpec = devices::Rig::defaultRig();
        QString uri = m_options.sourceUri;
        if (uri.isEmpty()) {
            uri = QStringLiteral("sim://?rate_hz=%1&realistic_noise=%2")
                      .arg(m_options.sampleRateHz)
                      .arg(m_options.realisticNoise ? 1 : 0);
        }
        m_rigSpec.devices[0].uri = uri;
    }
    const Robot robot = rigRobot();
    m_rig = std::make_unique<pipeline::RigRunner>(*m_registry, m_rigSpec, robot);
    connect(m_rig.get(), &pipeline::RigRunner::message, this, &MainWindow::addMessage);
    connect(m_rig.get(), &pipeline::RigRunner::statusChanged, this, [this] { refreshDevices(); });
    connect(m_rig.get(), &pipeline::RigRunner::deviceReplaced, this,
            &MainWindow::setUpReplacedDevice);
    // The form shows the new runner's device (the same row, or the first).
    m_deviceRow = -1;
    const auto showForm = [this] {
        const int row = m_devicesTable->currentRow();
        refreshDevices();
        if (m_rig->count() > 0) {
            const int shown = row >= 0 && row < m_rig->count() ? row : 0;
            if (m_devicesTable->currentRow() != shown) m_devicesTable->selectRow(shown);
            showDeviceSettings(shown);
        } else {
            showDeviceSettings(-1);
        }
    };
    for (int i = 0; i < m_rig->count(); ++i) {
        const pipeline::RigDeviceStatus& st = m_rig->status(i);
        if (!st.made) addMessage(st.name + ": cannot be made: " + st.lastError);
    }
    devices::Device* source = m_rig->deviceWithRole(devices::RigRole::Wrench);
    if (!source) {
        addMessage("rig '" + m_rigSpec.name + "': no wrench source could be made; nothing is estimated");
        m_sourceLabel->setText("source: none");
        showForm();
        return;
    }
    // The filter's cutoff must stay below the source's Nyquist frequency.
    if (source->nominalSampleRateHz() > 0) m_settingsWidget->setSampleRateHz(source->nominalSampleRateHz());
    try {
        // Rate 0: the filter follows the wrench device's own rate (WorkerSettings::sampleRateHz).
        m_worker = std::make_unique<pipeline::EstimatorWorker>(
            robot, workerSettings(m_settingsWidget->settings(), 0.0));
    } catch (const std::invalid_argument& e) {
        addMessage(QString("estimator: ") + e.what());
        return;
    }
    // Settings the worker refuses later (setSettings) are reported, not silently ignored.
    connect(m_worker.get(), &pipeline::EstimatorWorker::errorOccurred, this,
            [this](const QString& e) { addMessage("estimator: " + e); });
    connect(m_worker.get(), &pipeline::EstimatorWorker::tareApplied, this,
            &MainWindow::onTareApplied);
    m_rig->attachTo(*m_worker);
    if (auto* tipMass = findChild<QDoubleSpinBox*>("simulator.tipMass"); tipMass && tipMass->value() > 0)
        QMetaObject::invokeMethod(source, "setTipMass", Q_ARG(double, tipMass->value() * 1e-3));
    m_worker->setConfiguration(m_controls->configuration());
    // A session under review replays its tares in band, by sample time.
    if (source->kind() == QLatin1String("replay")) m_worker->setRecordedTares(m_sessionTares);
    devices::Device* drive = m_rig->deviceWithRole(devices::RigRole::Drive);
    auto* driveDevice = qobject_cast<devices::DriveDevice*>(drive);
    setUpDrive(drive, robot);
    // Real hardware moves per "Go"; the simulator follows the sliders (a newcomer's sliders act
    // live).
    setFollowSliders(!driveDevice);
    m_motionLabel->setText(driveDevice ? "  drive: idle" : "  drive: simulator");
    m_worker->start();
    m_rig->startAll();
    // A replay source (a session under review) is driven by the timeline, whatever restarted
    // the pipeline (a session opened, the robot edited, settings applied).
    connectReplay();
    showForm();
}

void MainWindow::setUpDrive(devices::Device* drive, const Robot& robot) {
    m_controls->setDriveConnected(drive &&
                                  (drive->capabilities() & devices::Capability::Configurations));
    if (!drive) return;
    auto* driveDevice = qobject_cast<devices::DriveDevice*>(drive);
    if (!driveDevice) {
        drive->setConfigurationSetpoint(m_controls->configuration());
        return;
    }
    // Set-points never bypass the robot's rules or the rig's limits (DriveDevice checks).
    driveDevice->setRobot(robot);
    driveDevice->setDriveLimits(m_rigSpec.driveLimits);
    connect(driveDevice, &devices::DriveDevice::setpointRejected, this,
            [this](devices::SetpointId, const QString& reason) {
                addMessage("drive: set-point refused: " + reason);
            });
    connect(driveDevice, &devices::DriveDevice::motionStateChanged, this,
            [this](devices::MotionState s) {
                m_motionLabel->setText(QString("  drive: ") + devices::toString(s));
            });
}

void MainWindow::setUpReplacedDevice(int index) {
    // Between the new device's attach and its (and the worker's) start: what startPipeline
    // does for it.
    devices::Device* d = m_rig ? m_rig->device(index) : nullptr;
    if (!d) return;
    if (d == source()) {
        // The filter's cutoff below the new rate's Nyquist frequency, the worker's filter
        // designed for that rate at its start.
        if (d->nominalSampleRateHz() > 0)
            m_settingsWidget->setSampleRateHz(d->nominalSampleRateHz());
        if (m_worker) m_worker->setSettings(workerSettings(m_settingsWidget->settings(), 0.0));
        if (auto* tipMass = findChild<QDoubleSpinBox*>("simulator.tipMass");
            tipMass && tipMass->value() > 0 && d->kind() == "simulator")
            QMetaObject::invokeMethod(d, "setTipMass", Q_ARG(double, tipMass->value() * 1e-3));
    }
    if (d == drive()) setUpDrive(d, rigRobot());
}

Robot MainWindow::rigRobot() const {
    // The rig's sensor calibration overrides the robot file's (rig.h).
    return devices::applyRigCalibration(m_robot, m_rigSpec);
}

void MainWindow::selectDevice(int row) {
    if (row >= 0 && row < m_devicesTable->rowCount()) m_devicesTable->selectRow(row);
    if (row != m_deviceRow) showDeviceSettings(row);
}

void MainWindow::showDeviceSettings(int row) {
    m_deviceRow = row;
    if (!m_rig || row < 0 || row >= m_rig->count()) {
        m_deviceForm->clearDevice("Select a device to see its settings");
        return;
    }
    const pipeline::RigDeviceStatus& st = m_rig->status(row);
    // The plugin's own description of its settings, the one that parses its URI.
    devices::DeviceUriParts parts;
    try {
        parts = devices::splitDeviceUri(st.uri);
    } catch (const devices::DeviceUriError& e) {
        m_deviceForm->clearDevice(st.name + ": " + QString::fromUtf8(e.what()));
        return;
    }
    const devices::DeviceFactory* factory = devices::factoryForScheme(*m_registry, parts.scheme);
    if (!factory) {
        m_deviceForm->clearDevice(st.name + ": no plugin takes '" + parts.scheme +
                                  "://' here, so its settings are not known");
        return;
    }
    const devices::SettingsSchema schema = factory->settingsSchema();
    QJsonObject settings;
    QString problem;
    try {
        settings = devices::settingsFromUri(parts, schema, st.uri);
    } catch (const devices::DeviceUriError& e) {
        // A rig's URI that its plugin refuses (the device is not made): its defaults, to fix.
        settings = schema.defaults();
        problem =
            "the rig's URI is refused, the defaults are shown: " + QString::fromUtf8(e.what());
    }
    m_deviceForm->setDevice(st.name + " (" + factory->displayName() + "): " + st.uri, schema,
                            parts.scheme, settings);
    if (!problem.isEmpty()) m_deviceForm->showError(problem);
}

bool MainWindow::applyDeviceUri(int row, const QString& uri) {
    if (!m_rig || row < 0 || row >= m_rig->count()) return false;
    const QString name = m_rig->status(row).name;
    QString error;
    if (!m_rig->replaceUri(row, uri, m_worker.get(), &error)) {
        m_deviceForm->showError("not applied: " + error);
        addMessage(name + ": settings not applied (" + uri + "): " + error);
        return false;
    }
    // The window's rig runs the new URI from now on (another robot restarts the pipeline on
    // it); the rig file is not rewritten.
    m_rigSpec.devices[row].uri = uri;
    m_options.rig = m_rigSpec;
    if (!m_worker && m_rig->status(row).roles.contains(devices::RigRole::Wrench)) {
        // No worker ran (no wrench source could be made before): start everything on it.
        stopPipeline();
        startPipeline();
    } else {
        refreshDevices();
        showDeviceSettings(row);
    }
    return true;
}

void MainWindow::stopPipeline() {
    // The recorder reads the worker's tap: it stops before the worker goes.
    if (isRecording()) {
        const QString dir = stopRecording();
        addMessage("recording stopped (the estimator restarts): " + dir);
    }
    m_recorder.reset();
    if (m_rig) m_rig->stopAll();
    if (m_worker) m_worker->stop();
    m_worker.reset();
    m_rig.reset();
}

devices::Device* MainWindow::drive() const {
    return m_rig ? m_rig->deviceWithRole(devices::RigRole::Drive) : nullptr;
}

bool MainWindow::followsSliders() const {
    return m_followAction->isChecked();
}

void MainWindow::setFollowSliders(bool follow) {
    m_followAction->setChecked(follow);
}

void MainWindow::requestSetpoint(const Configuration& q) {
    m_pendingSetpoint = q;
    m_havePendingSetpoint = true;
    if (followsSliders())
        sendSetpoint();
    else
        m_goAction->setEnabled(true);
}

void MainWindow::sendSetpoint() {
    if (!m_havePendingSetpoint) return;
    const Configuration q = m_pendingSetpoint;
    devices::Device* d = drive();
    // No set-point while the estimate is stale: the operator would steer blind.
    if (d && isStale(m_latest, steadyNowNs())) {
        statusBar()->showMessage("Refused: the estimate is stale (no sensor data); not moving", 8000);
        addMessage("drive: set-point refused: the estimate is stale");
        return;
    }
    m_havePendingSetpoint = false;
    m_goAction->setEnabled(false);
    if (auto* dd = qobject_cast<devices::DriveDevice*>(d)) {
        dd->moveTo(q);  // refusals arrive as setpointRejected (alarm, limits, rules)
    } else if (d) {
        d->setConfigurationSetpoint(q);  // the simulator's commanded configuration
    }
    // Until a device reports one, the estimator uses the requested configuration.
    if (m_worker) m_worker->setConfiguration(q);
}

void MainWindow::emergencyStop() {
    if (auto* dd = qobject_cast<devices::DriveDevice*>(drive())) {
        dd->emergencyStop();
        addMessage("drive: EMERGENCY STOP (feed hold, then reset)");
    } else {
        statusBar()->showMessage("No drive in the rig to stop", 4000);
    }
}

devices::Device* MainWindow::source() const {
    return m_rig ? m_rig->deviceWithRole(devices::RigRole::Wrench) : nullptr;
}

bool MainWindow::openRig(const QString& path, QString* error) {
    try {
        devices::Rig rig = devices::loadRigFile(path);
        Robot robot = m_robot;
        QString robotPath = m_robotPath;
        if (!rig.robot.isEmpty()) {
            robotPath = rig.robotPath(path);
            robot = loadRobotFile(QFile::encodeName(robotPath).toStdString());
        }
        m_options.rig = rig;
        m_options.rigPath = path;
        if (!setRobot(robot, robotPath, error)) return false;
        addMessage("rig: opened " + path + " (" + rig.name + ", " +
                   QString::number(rig.devices.size()) + " devices)");
        return true;
    } catch (const std::exception& e) {
        if (error) *error = QString::fromLocal8Bit(e.what());
        return false;
    }
}

void MainWindow::openRigDialog() {
    const QString path = QFileDialog::getOpenFileName(this, "Open rig", QString(), "Rig (*.json)");
    if (path.isEmpty()) return;
    QString error;
    if (!openRig(path, &error)) addMessage("rig: " + error);
}

void MainWindow::refreshDevices() {
    if (!m_devicesTable) return;
    const int n = m_rig ? m_rig->count() : 0;
    if (m_devicesTable->rowCount() != n) m_devicesTable->setRowCount(n);
    for (int i = 0; i < n; ++i) {
        const pipeline::RigDeviceStatus& s = m_rig->status(i);
        QStringList roles;
        for (devices::RigRole r : s.roles) roles << QString::fromLatin1(devices::toString(r));
        const QString error =
            s.lastError.isEmpty() ? QString()
                                  : s.lastErrorTime.toString("HH:mm:ss  ") + s.lastError;
        const QStringList cells = {s.name,
                                   roles.join(", "),
                                   pipeline::stateText(s),
                                   QString::number(s.rateHz, 'f', 0),
                                   QString::number(s.samples),
                                   QString::number(s.drops),
                                   QString::number(s.lost),
                                   error};
        for (int c = 0; c < static_cast<int>(cells.size()); ++c) {
            QTableWidgetItem* item = m_devicesTable->item(i, c);
            if (!item) {
                item = new QTableWidgetItem;
                item->setFlags(item->flags() & ~Qt::ItemIsEditable);
                m_devicesTable->setItem(i, c, item);
            }
            if (item->text() != cells[c]) item->setText(cells[c]);
            if (c == 1) item->setToolTip(s.uri);
        }
        const int buttonColumn = static_cast<int>(cells.size());
        auto* button = qobject_cast<QPushButton*>(m_devicesTable->cellWidget(i, buttonColumn));
        if (!button) {
            button = new QPushButton(m_devicesTable);
            button->setObjectName(QStringLiteral("devices.connect.%1").arg(i));
            m_devicesTable->setCellWidget(i, buttonColumn, button);
            connect(button, &QPushButton::clicked, this, [this, i] {
                if (!m_rig || i >= m_rig->count()) return;
                devices::Device* d = m_rig->device(i);
                if (!d) return;
                if (d->isRunning())
                    m_rig->stop(i);
                else
                    m_rig->start(i);
                refreshDevices();
            });
        }
        button->setEnabled(s.made);
        const bool running = s.made && m_rig->device(i)->isRunning();
        button->setText(running ? "Disconnect" : "Connect");
    }
    // The rig's calibration and tare: a rig reopens as it was left.
    QString text = "rig: " + m_rigSpec.name;
    if (!m_options.rigPath.isEmpty()) text += "  (" + m_options.rigPath + ")";
    if (m_rigSpec.p_BS) {
        const Vec3& p = *m_rigSpec.p_BS;
        text += QString("\nsensor mounting: translation %1, %2, %3 mm%4")
                    .arg(p.x() * 1e3, 0, 'f', 2)
                    .arg(p.y() * 1e3, 0, 'f', 2)
                    .arg(p.z() * 1e3, 0, 'f', 2)
                    .arg(m_rigSpec.R_BS ? ", rotation from the rig" : "");
    } else {
        text += "\nsensor mounting: the robot file's";
    }
    text += m_rigSpec.tare ? "\ntare: taken " + m_rigSpec.tare->takenAt : QString("\ntare: none in the rig");
    if (m_rigLabel->text() != text) m_rigLabel->setText(text);
}

void MainWindow::onTareApplied(const Wrench& tare_B, qint64 sampleHostNs) {
    statusBar()->showMessage("Sensor tared: the current wrench is the new zero", 5000);
    // At the time of the sample it was applied at, not when this slot heard of it: a replay
    // applies it from the next sample on (EstimatorWorker::setRecordedTares).
    if (isRecording())
        m_recorder->addEvent(QStringLiteral("tare"), QStringLiteral("estimator"),
                             QStringLiteral("tare applied (base frame, N and N·m)"), &tare_B,
                             sampleHostNs);
    if (m_options.rigPath.isEmpty() || !m_worker) return;  // no rig file: this session only
    // The rig keeps the tare as the sensor's bias (rig.h): the worker's base-frame tare moved
    // into the sensor frame and added to the bias it was taken on.
    const Robot robot = rigRobot();
    const Wrench offset_S = robot.sensor.tareOffset_S(tare_B);
    devices::RigTare tare;
    tare.wrench_S.force = robot.sensor.tare_S.force + offset_S.force;
    tare.wrench_S.moment = robot.sensor.tare_S.moment + offset_S.moment;
    tare.takenAt = QDateTime::currentDateTimeUtc().toString(Qt::ISODateWithMs);
    try {
        // Only the tare changes in the file: settings applied in the Devices dock stay this
        // session's, as the dock says.
        devices::Rig onDisk = devices::loadRigFile(m_options.rigPath);
        onDisk.tare = tare;
        devices::saveRigFile(onDisk, m_options.rigPath);  // atomic: QSaveFile
    } catch (const std::exception& e) {
        addMessage(QString("tare not saved to the rig file (it applies for this session): %1")
                       .arg(QString::fromUtf8(e.what())));
        return;
    }
    m_rigSpec.tare = tare;
    if (m_options.rig) m_options.rig->tare = tare;
    // The rig's bias now holds the tare; the robot the worker gets clears its own (setRobot),
    // so the input stays the same.
    m_worker->setRobot(rigRobot());
    refreshDevices();
    addMessage("tare saved to " + m_options.rigPath + " (taken " + tare.takenAt + ")");
}

bool MainWindow::setRobot(const Robot& robot, const QString& sourcePath, QString* error) {
    try {
        validateRobot(robot, sourcePath.isEmpty() ? "robot" : sourcePath.toStdString());
    } catch (const RobotError& e) {
        if (error) *error = QString::fromStdString(e.what());
        return false;
    }
    stopPipeline();
    m_robot = robot;
    m_robotPath = sourcePath;
    QVector<QColor> colors;
    for (int i = 0; i < m_robot.tubeCount(); ++i) colors.push_back(ui::BackboneView::tubeColor(i));
    m_controls->setTubeColors(colors);
    m_controls->setRobot(m_robot);
    m_controls->setConfiguration(Configuration::home(m_robot.tubeCount()));
    m_view->setRobot(m_robot);
    m_editor->setRobot(m_robot);
    m_latest = Snapshot{};
    startPipeline();
    setWindowTitle("ctrsense — " + QString::fromStdString(m_robot.name));
    return true;
}

void MainWindow::onFrame() {
    if (!m_worker) return;
    // Plot every sample since the last frame (the plot decimates to pixel columns), then the
    // newest snapshot for the 3D view and the status bar.
    pipeline::EstimatorWorker::PlotSample p;
    while (m_worker->plotSamples().tryPop(p)) m_plot->append(p.t, p.input_B, p.filtered_B);
    // One 3D frame at a time: while the last one is not drawn yet, do not ask for another (a
    // software-rendered frame can take longer than the timer period; queuing more only delays
    // the event loop).
    // A hidden view never draws: after 250 ms go on regardless.
    if (m_pendingReceivedNs != 0 && !m_view->isPlaceholder() &&
        steadyNowNs() - m_pendingSinceNs < 250'000'000)
        return;
    if (!m_worker->output().update()) {
        // No new sample: the source may have fallen silent. A stale shape is greyed and says
        // since when (ctr::isStale), never shown as live.
        const std::int64_t now = steadyNowNs();
        if (isStale(m_latest, now)) {
            const double silent = static_cast<double>(now - m_latest.receivedNs) * 1e-9;
            m_view->setStale(true, QString::fromStdString(ui::staleText(silent, m_latest.t)));
            if (now - m_statusUpdatedNs >= 250'000'000) {
                m_statusLabel->setText(QStringLiteral("estimate: stale (no sensor data for %1 s)")
                                           .arg(silent, 0, 'f', 1));
                m_statusUpdatedNs = now;
            }
        }
        return;
    }
    m_latest = m_worker->output().front();
    m_view->setStale(false);
    m_pendingReceivedNs = m_latest.receivedNs;
    m_pendingSinceNs = steadyNowNs();
    updateComparison();
    m_view->showSnapshot(m_latest);
    if (m_view->isPlaceholder()) onViewRendered(0);  // nothing to wait for
    // The status bar at 4 Hz: readable, and its labels' changing widths relayout the status
    // bar, which repaints beside the OpenGL view (costly under software OpenGL).
    const std::int64_t now = steadyNowNs();
    if (now - m_statusUpdatedNs >= 250'000'000) {
        updateStatus(m_latest);
        updateRecordStatus();
        if (!m_sessionPath.isEmpty() && m_latest.sequence >= 0) {
            m_timeline->setCursorTime(m_latest.t);
            m_timeline->setSkippedEstimates(m_latest.skipped);
        }
        if (m_rig) m_rig->poll(now);
        refreshDevices();
        m_statusUpdatedNs = now;
        // The display rate follows what repainting costs (FramePacer): at most 60 % of the GUI
        // thread goes to drawing.
        const int interval = m_pacer.intervalMs();
        if (interval != m_frameTimer.interval()) m_frameTimer.setInterval(interval);
    }
    // The configuration the estimator used is what the source reports: for a drive its actual
    // positions, for the simulator the commanded ones once it has applied them.
    if (devices::Device* drive = m_rig ? m_rig->deviceWithRole(devices::RigRole::Drive) : nullptr;
        drive && (drive->capabilities() & devices::Capability::Configurations))
        m_controls->setActualConfiguration(m_latest.q);
}

void MainWindow::updateComparison() {
    // The re-estimated set's backbone at the shown sample (Markers dock, Compare): the model
    // runs again only when the sample changes, so a paused replay costs nothing per frame.
    if (!m_markersPanel || !m_markersPanel->comparison() || m_latest.sequence < 0) {
        m_view->clearComparison();
        m_comparisonT = std::numeric_limits<double>::quiet_NaN();
        return;
    }
    const void* set = m_markersPanel->comparison().get();
    if (m_latest.t == m_comparisonT && set == m_comparisonOf) return;
    m_comparisonT = m_latest.t;
    m_comparisonOf = set;
    if (m_markersPanel->comparisonBackboneAt(m_latest.t, m_comparisonBackbone))
        m_view->showComparison(m_comparisonBackbone, m_markersPanel->comparisonLabel());
    else
        m_view->clearComparison();  // no estimate at this sample: nothing drawn, never a stale one
}

bool MainWindow::event(QEvent* e) {
    if (e->type() != QEvent::UpdateRequest) return QMainWindow::event(e);
    // The whole window's repaint: every dirty widget painted, then flushed to the screen.
    const std::int64_t t0 = steadyNowNs();
    const bool handled = QMainWindow::event(e);
    m_pacer.addRepaint(static_cast<double>(steadyNowNs() - t0) * 1e-6);
    return handled;
}

void MainWindow::onViewRendered(double) {
    if (m_pendingReceivedNs == 0) return;
    ++m_frames;
    m_latencies.push_back(static_cast<double>(steadyNowNs() - m_pendingReceivedNs) * 1e-6);
    if (m_latencies.size() > 200000) m_latencies.erase(m_latencies.begin(), m_latencies.begin() + 100000);
    m_pendingReceivedNs = 0;
}

void MainWindow::clearFrameStats() {
    m_frames = 0;
    m_framesAtStatus = 0;
    m_latencies.clear();
}

void MainWindow::updateStatus(const Snapshot& s) {
    devices::Device* wrenches = source();
    m_sourceLabel->setText(wrenches && wrenches->isRunning()
                               ? "source: " + wrenches->kind() + ", running"
                               : QString("source: stopped"));
    // Frames over the status bar's last period (about 250 ms).
    const std::int64_t now = steadyNowNs();
    const double dt = static_cast<double>(now - m_statusUpdatedNs) * 1e-9;
    const double fps =
        m_statusUpdatedNs > 0 && dt > 0 ? static_cast<double>(m_frames - m_framesAtStatus) / dt : 0;
    m_framesAtStatus = m_frames;
    m_rateLabel->setText(QString("samples %1 Hz | estimates %2 Hz | display %3 fps")
                             .arg(s.sampleRateHz, 0, 'f', 0)
                             .arg(s.estimateRateHz, 0, 'f', 0)
                             .arg(fps, 0, 'f', 0));
    const double latency = m_latencies.empty() ? 0 : m_latencies.back();
    m_latencyLabel->setText(QString("latency %1 ms").arg(latency, 0, 'f', 1));
    m_skipLabel->setText(statusCountersText(s));
    m_statusLabel->setText(statusEstimateText(s));
}

QString statusCountersText(const Snapshot& s) {
    QString text = QString("skipped %1 | failed %2").arg(s.skipped).arg(s.failed);
    if (const std::string counts = ui::statusCountsText(s.statusCounts); !counts.empty())
        text += " (" + QString::fromStdString(counts) + ")";
    // Samples the wrench plot never got (the GUI fell behind by more than its 8 s queue).
    if (s.plotDropped > 0) text += QString(" | plot gaps %1").arg(s.plotDropped);
    return text;
}

QString statusEstimateText(const Snapshot& s) {
    if (s.status != EstimateStatus::Ok) return QString("estimate: ") + toString(s.status);
    return s.sequence < 0 ? QString("no estimate yet") : QString("estimate ok");
}

void MainWindow::addMessage(const QString& text) {
    if (isRecording()) m_recorder->addEvent(QStringLiteral("message"), QStringLiteral("gui"), text);
    const QString line = QDateTime::currentDateTime().toString("HH:mm:ss  ") + text;
    m_messages->addItem(line);
    m_messages->scrollToBottom();
    statusBar()->showMessage(text, 8000);
}

QStringList MainWindow::messages() const {
    QStringList out;
    for (int i = 0; i < m_messages->count(); ++i) out << m_messages->item(i)->text();
    return out;
}

void MainWindow::openRobot() {
    const QString path = QFileDialog::getOpenFileName(this, "Open robot", QString(),
                                                      "Robot files (*.json)");
    if (path.isEmpty()) return;
    try {
        const Robot r = loadRobotFile(path.toStdString());
        QString error;
        if (!setRobot(r, path, &error)) addMessage(error);
    } catch (const RobotError& e) {
        addMessage(QString::fromStdString(e.what()));
    }
}

void MainWindow::saveRobotAs() {
    const QString path = QFileDialog::getSaveFileName(this, "Save robot", m_robotPath,
                                                      "Robot files (*.json)");
    if (path.isEmpty()) return;
    try {
        saveRobotFile(m_robot, path.toStdString());
        m_robotPath = path;
        statusBar()->showMessage("Saved " + path, 5000);
    } catch (const RobotError& e) {
        addMessage(QString::fromStdString(e.what()));
    }
}

void MainWindow::saveScreenshot() {
    // File > Export > 3D view (export_dialogs.h): size, camera, transparency, scale bar, time.
    const QString path = gui::export3dView(this, m_view, m_settings.get(), QFileInfo(m_sessionPath).fileName(),
                                           [this](const QString& m) { addMessage(m); });
    if (!path.isEmpty()) statusBar()->showMessage("Saved " + path, 5000);
}

void MainWindow::saveSettings() {
    if (!m_settings) return;  // refused at start (a FIFO, a directory, too large)
    GuiSettings g;
    g.geometry = saveGeometry();
    g.state = saveState();
    g.darkTheme = m_dark;
    g.robotPath = m_robotPath;
    g.estimator = m_settingsWidget->settings();
    for (QAction* a : findChildren<QAction*>())
        if (a->objectName().startsWith("overlay/")) g.overlays.insert(a->objectName(), a->isChecked());
    writeGuiSettings(*m_settings, g);
    m_settings->sync();
    if (m_settings->status() != QSettings::NoError)
        addMessage("settings: cannot write " + m_settings->fileName());
}

void MainWindow::applySettings(const GuiSettings& g) {
    // QMainWindow judges its own blobs; one it cannot use is reported, not silently dropped.
    if (!g.geometry.isEmpty() && !restoreGeometry(g.geometry))
        addMessage("settings: window/geometry: not a saved window geometry; ignored");
    if (!g.state.isEmpty() && !restoreState(g.state))
        addMessage("settings: window/state: not a saved window layout; ignored");
    // Values outside the widget's current limits (the cutoff at a slow source's Nyquist) are
    // capped there.
    m_settingsWidget->setSettings(g.estimator);
    for (QAction* a : findChildren<QAction*>()) {
        if (auto it = g.overlays.constFind(a->objectName()); it != g.overlays.cend())
            a->setChecked(it.value());
        if (a->objectName() == "theme/dark") a->setChecked(g.darkTheme);
    }
}

void MainWindow::closeEvent(QCloseEvent* event) {
    saveSettings();
    stopPipeline();
    event->accept();
}

QString MainWindow::sessionsFolder() const {
    if (!m_sessionsFolder.isEmpty()) return m_sessionsFolder;
    if (m_settings) {
        const QString saved = m_settings->value("sessions/folder").toString();
        if (!saved.isEmpty()) return saved;
    }
    return QDir(QStandardPaths::writableLocation(QStandardPaths::HomeLocation)).filePath("ctrsense-sessions");
}

void MainWindow::setSessionsFolder(const QString& dir) {
    m_sessionsFolder = dir;
    if (m_settings) m_settings->setValue("sessions/folder", dir);
}

bool MainWindow::isRecording() const { return m_recorder && m_recorder->isRecording(); }

bool MainWindow::startRecording(const QString& dirIn, QString* error) {
    auto fail = [&](const QString& why) {
        if (error) *error = why;
        if (m_recordAction) m_recordAction->setChecked(false);
        return false;
    };
    if (isRecording()) return fail("a recording is already running");
    if (!m_worker || !m_worker->isRunning()) return fail("nothing to record: the estimator is not running");
    QString dir = dirIn;
    if (dir.isEmpty()) {
        const QString base = sessionsFolder();
        if (!QDir().mkpath(base)) return fail(base + ": cannot create the sessions folder");
        dir = QDir(base).filePath("session-" + QDateTime::currentDateTime().toString("yyyyMMdd-HHmmss"));
        for (int k = 2; QFileInfo::exists(dir); ++k)
            dir = QDir(base).filePath("session-" + QDateTime::currentDateTime().toString("yyyyMMdd-HHmmss") +
                                      "-" + QString::number(k));
    }
    if (!m_recorder) {
        m_recorder = std::make_unique<pipeline::SessionRecorder>(*m_worker);
        connect(m_recorder.get(), &pipeline::SessionRecorder::failed, this, [this](const QString& m) {
            addMessage("recording stopped: " + m);
            stopRecording();
        });
    }
    // The one description of a live run (the CLI's record and the sweep use it too).
    session::SessionInfo info = pipeline::describeRun(*m_worker, m_rig.get(), m_rigSpec.name.toStdString(),
                                                      QCoreApplication::applicationVersion().toStdString());
    pipeline::SessionRecorder::Options o;
    o.drive = qobject_cast<devices::DriveDevice*>(drive());
    o.initialConfiguration = m_latest.sequence >= 0 ? m_latest.q : m_controls->configuration();
    QString why;
    if (!m_recorder->start(dir, info, o, &why)) return fail(why);
    if (m_recordAction) m_recordAction->setChecked(true);
    addMessage("recording to " + dir);
    updateRecordStatus();
    return true;
}

QString MainWindow::stopRecording() {
    if (!isRecording()) return {};
    const pipeline::SessionRecorder::Status st = m_recorder->stop();
    if (m_recordAction) m_recordAction->setChecked(false);
    addMessage(QString("recorded %1: %2 s, %3 wrench rows%4")
                   .arg(st.dir)
                   .arg(st.elapsedS, 0, 'f', 1)
                   .arg(st.wrenchRows)
                   .arg(st.failed ? " (stopped by: " + st.error + ")" : QString()));
    updateRecordStatus();
    return st.dir;
}

void MainWindow::updateRecordStatus() {
    if (!m_recordLabel) return;
    if (!isRecording()) {
        m_recordLabel->clear();
        return;
    }
    const pipeline::SessionRecorder::Status st = m_recorder->status();
    const auto secs = static_cast<qint64>(st.elapsedS);
    const QStorageInfo disk(st.dir);
    const double freeGb = static_cast<double>(disk.bytesAvailable()) / 1e9;
    m_recordLabel->setText(QString("\u25CF REC %1:%2  %3 rows  %4 GB free%5")
                               .arg(secs / 60, 2, 10, QChar('0'))
                               .arg(secs % 60, 2, 10, QChar('0'))
                               .arg(st.wrenchRows)
                               .arg(freeGb, 0, 'f', 1)
                               .arg(st.lost > 0 ? QString("  %1 LOST").arg(st.lost) : QString()));
    m_recordLabel->setToolTip(st.dir);
}

// ---- Review: a recorded session through the replay device ----------------------------------

QStringList MainWindow::recentSessions() const {
    return m_settings ? m_settings->value("sessions/recent").toStringList() : QStringList();
}

void MainWindow::updateRecentMenu() {
    if (!m_recentMenu) return;
    m_recentMenu->clear();
    const QStringList recent = recentSessions();
    for (const QString& dir : recent) {
        m_recentMenu->addAction(dir, this, [this, dir] {
            QString error;
            if (!openSession(dir, &error)) addMessage("session: " + error);
        });
    }
    m_recentMenu->setEnabled(!recent.isEmpty());
}

// A session's background indexing (openSession): the thread extends the indexes
// (Session::buildIndexes, which appends to the sidecars) with progress and cancel; the GUI thread
// polls the progress and, when the thread has ended, finishes the opening (onSessionIndexed).
struct MainWindow::SessionIndexing {
    QString dir;
    std::unique_ptr<session::Session> session;
    std::atomic<bool> cancel{false}, done{false};
    std::atomic<int> permille{0};
    bool cancelled = false;  // written by the thread before `done`
    QString error;
    std::thread thread;
    ~SessionIndexing() {
        cancel.store(true);
        if (thread.joinable()) thread.join();
    }
};

bool MainWindow::beginSession(const QString& dir, QString* error, bool* pending) {
    *pending = false;
    if (m_indexing) {
        if (error) *error = "another session (" + m_indexing->dir + ") is being indexed";
        return false;
    }
    std::unique_ptr<session::Session> s;
    try {
        s = std::make_unique<session::Session>(QFile::encodeName(dir).toStdString());
    } catch (const std::exception& e) {
        if (error) *error = QString::fromLocal8Bit(e.what());
        return false;
    }
    if (s->indexesComplete()) return prepareSession(dir, error, std::move(s));
    // Indexed here, once, before the replay starts (the replay device's start() would
    // otherwise index it again), on a thread: an hour-long session takes a while to scan.
    if (!m_indexWidget) {
        m_indexWidget = new QWidget(this);
        auto* layout = new QHBoxLayout(m_indexWidget);
        layout->setContentsMargins(0, 0, 0, 0);
        auto* bar = new QProgressBar(m_indexWidget);
        bar->setObjectName("session.indexProgress");
        bar->setRange(0, 1000);
        bar->setMaximumWidth(160);
        auto* cancel = new QPushButton("Cancel", m_indexWidget);
        cancel->setObjectName("session.indexCancel");
        connect(cancel, &QPushButton::clicked, this, &MainWindow::cancelSessionIndexing);
        layout->addWidget(bar);
        layout->addWidget(cancel);
        auto* poll = new QTimer(m_indexWidget);
        poll->setInterval(100);
        connect(poll, &QTimer::timeout, this, [this, bar] {
            if (m_indexing) bar->setValue(m_indexing->permille.load());
        });
        poll->start();
        statusBar()->addPermanentWidget(m_indexWidget);
    }
    m_indexWidget->findChild<QProgressBar*>()->setValue(0);
    m_indexWidget->show();
    statusBar()->showMessage("Indexing " + dir + "...");
    m_indexing = std::make_unique<SessionIndexing>();
    SessionIndexing* job = m_indexing.get();
    job->dir = dir;
    job->session = std::move(s);
    job->thread = std::thread([this, job] {
        try {
            job->cancelled = !job->session->buildIndexes([job](double f) {
                job->permille.store(static_cast<int>(f * 1000));
                return !job->cancel.load();
            });
        } catch (const std::exception& e) {
            job->error = QString::fromLocal8Bit(e.what());
        }
        job->done.store(true);
        // Queued to this window (dropped if it is gone: its destructor joins this thread).
        QMetaObject::invokeMethod(this, &MainWindow::onSessionIndexed, Qt::QueuedConnection);
    });
    *pending = true;
    return true;
}

void MainWindow::cancelSessionIndexing() {
    if (m_indexing) m_indexing->cancel.store(true);
}

void MainWindow::onSessionIndexed() {
    if (!m_indexing || !m_indexing->done.load()) return;
    std::unique_ptr<SessionIndexing> job = std::move(m_indexing);
    job->thread.join();
    m_indexWidget->hide();
    const QString dir = job->dir;
    QString why = job->error;
    if (job->cancelled) why = "indexing " + dir + " cancelled: the session is not opened";
    else if (why.isEmpty() && isRecording()) why = "stop the recording before opening a session";
    if (why.isEmpty() && prepareSession(dir, &why, std::move(job->session)) &&
        setRobot(m_robot, QString(), &why)) {
        addMessage("session: opened " + dir);
        return;
    }
    statusBar()->showMessage("Session not opened", 4000);
    addMessage("session: " + why);
}

bool MainWindow::prepareSession(const QString& dir, QString* error,
                                std::unique_ptr<session::Session> s) {
    if (!s) {
        try {
            s = std::make_unique<session::Session>(QFile::encodeName(dir).toStdString());
        } catch (const std::exception& e) {
            if (error) *error = QString::fromLocal8Bit(e.what());
            return false;
        }
    }
    const session::SessionInfo& info = s->info();
    // The estimator as it was recorded (the operator may change it to re-estimate).
    try {
        const pipeline::WorkerSettings ws = pipeline::workerSettingsFrom(info.estimator);
        ui::EstimatorSettings es = m_settingsWidget->settings();
        es.estimator = ws.estimator;
        es.model = ws.model;
        es.filterOn = ws.filterOn;
        es.filterOrder = ws.filterOrder;
        es.filterCutoffHz = ws.filterCutoffHz;
        m_settingsWidget->setSettings(es);
    } catch (const std::exception& e) {
        addMessage(QString("session: estimator settings not used: ") + e.what());
    }
    m_robot = info.robot;
    m_robotPath.clear();
    devices::Rig rig;
    rig.name = "session " + QFileInfo(dir).fileName();
    QUrlQuery q;
    q.addQueryItem("session", QString::fromUtf8(QUrl::toPercentEncoding(QFileInfo(dir).absoluteFilePath())));
    q.addQueryItem("autoplay", "0");
    rig.devices.push_back({QStringLiteral("replay"), "replay://?" + q.toString(QUrl::FullyEncoded),
                           {devices::RigRole::Wrench, devices::RigRole::Drive, devices::RigRole::Tracker}});
    m_options.rig = rig;
    m_options.rigPath.clear();
    m_options.sourceUri.clear();
    m_sessionPath = dir;
    m_sessionTares = session::recordedTares(s->readEvents());
    // The overview from the indexes (complete: beginSession indexed them in the background
    // first, with progress and Cancel in the status bar).
    auto showOverview = [this, dir](session::Session& ss) {
        const session::StreamReader& w = ss.wrench();
        std::vector<ui::TimelineStrip::Band> bands(3);
        for (int k = 0; k < 3; ++k) {
            const int c = w.column(k == 0 ? "fx" : k == 1 ? "fy" : "fz");
            for (const session::OverviewBin& b : session::overview(w, static_cast<std::size_t>(c), 1200))
                bands[static_cast<std::size_t>(k)].minMax.emplace_back(b.min, b.max);
        }
        m_timeline->setOverview(w.firstT(), w.lastT(), std::move(bands));
        m_timeline->setCursorTime(w.firstT());
    };
    showOverview(*s);
    for (const std::string& w : s->warnings()) addMessage("session: " + QString::fromStdString(w));
    m_markersPanel->setSession(dir);  // evaluated in the background when it has markers
    m_markersDock->setVisible(QFileInfo::exists(dir + "/" + session::kMarkersCsv));
    m_timelineDock->show();
    m_timelineDock->setWindowTitle("Session: " + dir);
    if (m_settings) {
        QStringList recent = recentSessions();
        recent.removeAll(dir);
        recent.prepend(dir);
        while (recent.size() > 8) recent.removeLast();
        m_settings->setValue("sessions/recent", recent);
    }
    updateRecentMenu();
    return true;
}

bool MainWindow::openSession(const QString& dir, QString* error) {
    if (isRecording()) {
        if (error) *error = "stop the recording before opening a session";
        return false;
    }
    bool pending = false;
    if (!beginSession(dir, error, &pending)) return false;
    if (pending) return true;  // onSessionIndexed() goes on
    QString why;
    if (!setRobot(m_robot, QString(), &why)) {
        if (error) *error = why;
        return false;
    }
    addMessage("session: opened " + dir);
    return true;
}

void MainWindow::connectReplay() {
    devices::Device* replay = source();
    if (!m_timeline) return;
    if (!replay || replay->kind() != QLatin1String("replay")) {
        // A live rig again (File > Open rig after a review): no session, no timeline.
        m_sessionPath.clear();
        m_timelineDock->hide();
        m_markersPanel->setSession({});
        m_markersDock->hide();
        return;
    }
    // The replay device comes from its plugin: its controls are reached through Qt's
    // meta-object system by name (as the simulator's setTipMass), never by a cast across the
    // plugin boundary.
    QPointer<devices::Device> dev(replay);
    auto call = [dev](const char* method, auto... args) {
        if (dev) QMetaObject::invokeMethod(dev, method, Qt::DirectConnection, args...);
    };
    disconnect(m_timeline, nullptr, this, nullptr);
    connect(m_timeline, &ui::SessionTimeline::playRequested, this, [call] { call("play"); });
    connect(m_timeline, &ui::SessionTimeline::pauseRequested, this, [call] { call("pause"); });
    connect(m_timeline, &ui::SessionTimeline::seekRequested, this, [call](double s) { call("seek", Q_ARG(double, s)); });
    connect(m_timeline, &ui::SessionTimeline::stepRequested, this, [call](int d) {
        call(d > 0 ? "stepForward" : "stepBack");
    });
    connect(m_timeline, &ui::SessionTimeline::jumpRequested, this, [call](double s) { call("jump", Q_ARG(double, s)); });
    connect(m_timeline, &ui::SessionTimeline::speedChanged, this, [call](double v) { call("setSpeed", Q_ARG(double, v)); });
    connect(m_timeline, &ui::SessionTimeline::loopChanged, this, [call](bool on, double a, double b) {
        if (on)
            call("setLoop", Q_ARG(double, a), Q_ARG(double, b));
        else
            call("clearLoop");
    });
    // After a jump the plots clear (the worker restarts its filter by itself): no transient.
    connect(replay, SIGNAL(seeked(double)), this, SLOT(onReplaySeeked(double)));
    connect(replay, SIGNAL(playingChanged(bool)), m_timeline, SLOT(setPlaying(bool)));
}

void MainWindow::onReplaySeeked(double t) {
    // The worker restarted its filter and gate itself, in band, at the jump in t
    // (EstimatorWorker, "Seeks"): restarting it again here, a few samples late, would be a
    // transient of its own.
    m_plot->clear();
    m_timeline->setCursorTime(t);
}

}  // namespace ctr::gui
