#pragma once
/// The ctrsense operator window: the 3D backbone view in the middle, wrench plots below, tube
/// controls and estimator settings at the side, the robot editor in a dock. It owns the source
/// device and the estimator worker and polls the worker's latest snapshot on a display-rate
/// timer (the worker never calls into the GUI).

#include <QMainWindow>
#include <QPointer>
#include <QTimer>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "ctr/devices/rig.h"
#include "ctr/session.h"
#include "ctr/robot.h"
#include "ctr/snapshot.h"
#include "run_stats.h"

class QLabel;
class QListWidget;
class QTableWidget;
class QAction;
class QDockWidget;
class QMenu;
class QSettings;

namespace ctr::devices {
class Device;
class DeviceRegistry;
}  // namespace ctr::devices
namespace ctr::pipeline {
class EstimatorWorker;
class SessionRecorder;
class RigRunner;
}
namespace ctr::ui {
class BackboneView;
class WrenchPlot;
class TubeControls;
class RobotEditor;
class EstimatorSettingsWidget;
class SessionTimeline;
struct EstimatorSettings;
}  // namespace ctr::ui

namespace ctr::gui {

struct GuiSettings;
class DeviceSettingsForm;
class SessionEvaluationPanel;

/// The status bar's counters: "skipped 0 | failed 4 (outlier 3 · saturated 1)", then
/// " | plot gaps N" when the plot missed samples. The failures are s.failed; the parenthesis
/// lists the non-ok statuses that occurred, by statusWord (ui::statusCountsText).
QString statusCountersText(const Snapshot& s);
/// The status bar's estimate label: "estimate ok", "estimate: <toString(status)>" when the
/// newest sample is not ok, "no estimate yet" before the first sample.
QString statusEstimateText(const Snapshot& s);

struct MainWindowOptions {
    /// A robot already loaded (main loads --robot first, to exit 1 on a bad file); robotPath
    /// then names its file. Without one: robotPath is loaded, or, when empty, the last robot
    /// (settings), or the bundled example; a file that fails falls back to the example, with
    /// the reason in the Messages dock.
    std::optional<Robot> robot;
    QString robotPath;
    double sampleRateHz = 1000;   ///< the simulated sensor's rate (the default rig)
    /// A rig (main loads --rig first, to exit 1 on a bad file), rigPath its file; or a device
    /// URI (--source) as a rig of one holding every role. Neither: the simulated robot (sim://).
    std::optional<devices::Rig> rig;
    QString rigPath;
    QString sourceUri;
    /// A recorded session to review (--session): its robot, and a replay device in every role
    /// (docs/session-format.md). Takes the place of rig and source.
    QString sessionPath;
    bool realisticNoise = true;   ///< simulated sensor noise, bias and coupling
    /// empty: the user's settings file (userSettingsPath()); else this INI file. Opened once;
    /// one that settingsFileProblem refuses is neither read nor written (a message says so).
    QString settingsPath;
    bool restoreSettings = true;
};

class MainWindow : public QMainWindow {
    Q_OBJECT
public:
    explicit MainWindow(const MainWindowOptions& options, QWidget* parent = nullptr);
    ~MainWindow() override;

    const Robot& robot() const { return m_robot; }
    /// The newest snapshot the window has taken from the worker.
    const Snapshot& latestSnapshot() const { return m_latest; }
    /// Frames that showed a new snapshot, and each one's latency (sample taken by the estimator
    /// -> frame drawn), ms.
    std::int64_t frameCount() const { return m_frames; }
    const std::vector<double>& latenciesMs() const { return m_latencies; }
    void clearFrameStats();

    ui::BackboneView* view() const { return m_view; }
    ui::TubeControls* tubeControls() const { return m_controls; }
    ui::EstimatorSettingsWidget* estimatorSettings() const { return m_settingsWidget; }
    devices::DeviceRegistry& registry() const { return *m_registry; }
    pipeline::EstimatorWorker* worker() const { return m_worker.get(); }
    /// The wrench source (null if none could be made).
    devices::Device* source() const;
    /// The rig's devices (null while no rig runs).
    pipeline::RigRunner* rig() const { return m_rig.get(); }
    /// Opens a rig file: its robot (if it names one) and its devices replace the current ones.
    bool openRig(const QString& path, QString* error = nullptr);
    /// Drive controls: follow the sliders (true) or go per move.
    bool followsSliders() const;
    void setFollowSliders(bool follow);
    /// The Devices dock's settings form (the selected device's, objectName "devices.settings").
    DeviceSettingsForm* deviceSettingsForm() const { return m_deviceForm; }
    /// Shows device `row`'s settings in the form (what selecting its row in the table does).
    void selectDevice(int row);
    /// Runs device `row` with `uri` (the form's Apply): RigRunner::replaceUri with the worker;
    /// the window's rig keeps the new URI for later restarts (not written to the rig file).
    /// False, with the reason on the form's error line and in the Messages dock, if the
    /// device cannot be made with it (the old one runs on).
    bool applyDeviceUri(int row, const QString& uri);
    /// Messages shown to the operator (plugin failures, device errors), newest last.
    QStringList messages() const;

    /// Applies a robot (from a file or the editor): restarts the source and the worker on it.
    bool setRobot(const Robot& robot, const QString& sourcePath, QString* error = nullptr);
    /// Saves window geometry, layout and settings now (also done on close).
    void saveSettings();

    /// Recording (File > Record, Ctrl+R, the toolbar's record button): the live run into a new
    /// session folder (docs/session-format.md). `dir` empty: a new folder named after the time
    /// in sessionsFolder(). False with the reason in *error (the folder cannot be made, nothing
    /// runs). A disk error later stops the recording with a message; what was written stays.
    bool startRecording(const QString& dir = {}, QString* error = nullptr);
    /// Stops and closes the session; returns its folder (empty if none was recording).
    QString stopRecording();
    bool isRecording() const;
    /// The recorder (null before the first recording).
    pipeline::SessionRecorder* recorder() const { return m_recorder.get(); }
    /// Review (issue 11): opens a session folder: its robot and estimator settings, and a replay
    /// device (replay://) in every role; the timeline dock shows its overview and drives the
    /// replay. False with the reason (not a session, a bad file, another still indexing).
    /// Remembered in recentSessions(). A session whose index is incomplete (a crash, a copy) is
    /// indexed first on a background thread, with progress and Cancel in the status bar
    /// (isIndexingSession()); the replay starts when it finishes (then sessionPath() is set), and
    /// a cancel or an error leaves the session closed and the current rig running.
    bool openSession(const QString& dir, QString* error = nullptr);
    bool isIndexingSession() const { return m_indexing != nullptr; }
    /// Cancels the background indexing of a session being opened (the Cancel button).
    void cancelSessionIndexing();
    /// The session under review (empty when live).
    QString sessionPath() const { return m_sessionPath; }
    ui::SessionTimeline* timeline() const { return m_timeline; }
    /// The Markers dock (issue 11): the evaluation of the reviewed session against its markers.
    SessionEvaluationPanel* markersPanel() const { return m_markersPanel; }
    /// The sessions opened most recently, newest first (at most 8; File > Recent sessions).
    QStringList recentSessions() const;
    /// Where new sessions go (remembered; default ~/ctrsense-sessions).
    QString sessionsFolder() const;
    void setSessionsFolder(const QString& dir);

private slots:
    void onReplaySeeked(double t);

protected:
    void closeEvent(QCloseEvent* event) override;
    bool event(QEvent* event) override;  // times every repaint of the window for the pacer

private:
    void buildUi();
    void buildMenus();
    void startPipeline();
    void stopPipeline();
    void onFrame();
    void updateComparison();
    void onViewRendered(double ms);
    void updateStatus(const Snapshot& s);
    void addMessage(const QString& text);
    void applyTheme(bool dark);
    void applySettings(const GuiSettings& settings);
    void openRobot();
    void saveRobotAs();
    void saveScreenshot();

    MainWindowOptions m_options;
    std::unique_ptr<QSettings> m_settings;  ///< null when the file was refused
    Robot m_robot;
    QString m_robotPath;
    std::unique_ptr<devices::DeviceRegistry> m_registry;
    std::unique_ptr<pipeline::RigRunner> m_rig;
    devices::Rig m_rigSpec;  ///< the rig the window runs (its file: m_options.rigPath)
    std::unique_ptr<pipeline::EstimatorWorker> m_worker;
    std::unique_ptr<pipeline::SessionRecorder> m_recorder;
    QAction* m_recordAction = nullptr;
    QLabel* m_recordLabel = nullptr;
    QString m_sessionsFolder;
    void updateRecordStatus();
    // Review.
    QString m_sessionPath;
    std::vector<session::RecordedTare> m_sessionTares;  // the session's, replayed by the worker
    ui::SessionTimeline* m_timeline = nullptr;
    QDockWidget* m_timelineDock = nullptr;
    QMenu* m_recentMenu = nullptr;
    SessionEvaluationPanel* m_markersPanel = nullptr;
    QDockWidget* m_markersDock = nullptr;
    bool prepareSession(const QString& dir, QString* error,
                        std::unique_ptr<session::Session> opened = {});
    // Background indexing of a session being opened (openSession); the rest of the opening
    // runs on this thread when it finishes.
    struct SessionIndexing;
    std::unique_ptr<SessionIndexing> m_indexing;
    QWidget* m_indexWidget = nullptr;  // status bar: progress and Cancel
    /// Opens the session: prepared at once if its index is complete, else indexing starts
    /// (*pending true) and onSessionIndexed() prepares it and starts its replay.
    bool beginSession(const QString& dir, QString* error, bool* pending);
    void onSessionIndexed();
    void connectReplay();
    void updateRecentMenu();
    Snapshot m_latest;
    Backbone m_comparisonBackbone;  ///< the comparison estimate at m_comparisonT (updateComparison)
    double m_comparisonT = std::numeric_limits<double>::quiet_NaN();
    const void* m_comparisonOf = nullptr;  ///< the comparison m_comparisonBackbone came from
    std::int64_t m_pendingReceivedNs = 0;  ///< the shown snapshot's sample time, for latency
    std::int64_t m_pendingSinceNs = 0;     ///< when that frame was requested
    std::int64_t m_statusUpdatedNs = 0;
    std::int64_t m_frames = 0;
    std::vector<double> m_latencies;
    QTimer m_frameTimer;
    FramePacer m_pacer;
    std::int64_t m_framesAtStatus = 0;
    bool m_dark = false;

    ui::BackboneView* m_view = nullptr;
    ui::WrenchPlot* m_plot = nullptr;
    ui::TubeControls* m_controls = nullptr;
    ui::EstimatorSettingsWidget* m_settingsWidget = nullptr;
    ui::RobotEditor* m_editor = nullptr;
    QListWidget* m_messages = nullptr;
    QTableWidget* m_devicesTable = nullptr;
    QLabel* m_rigLabel = nullptr;
    void refreshDevices();
    /// A tare finished: with a rig file open, it becomes the rig's sensor bias (tare.wrench_S,
    /// taken_at now), saved to the file; the worker's own tare is folded into it.
    void onTareApplied(const Wrench& tare_B, qint64 sampleHostNs);
    void openRigDialog();
    void showDeviceSettings(int row);
    /// A device replaced by the form (RigRunner::deviceReplaced): set up as startPipeline does.
    void setUpReplacedDevice(int index);
    /// The drive as the window uses it: the robot and the rig's limits, its refusals and motion
    /// state shown; a simulator (no DriveDevice) gets the sliders' configuration.
    void setUpDrive(devices::Device* drive, const Robot& robot);
    /// The robot with the rig's calibration and tare in place of the file's (what runs).
    Robot rigRobot() const;
    DeviceSettingsForm* m_deviceForm = nullptr;
    int m_deviceRow = -1;  ///< the device the form shows
    /// The drive controls: the set-point the sliders ask for goes to the rig's drive at once
    /// ("follow the sliders", the default for the simulator, so a newcomer's sliders act live)
    /// or on "Go" (the default for real hardware: a drive moves only when asked). Refused while
    /// the estimate is stale; the drive itself refuses in alarm and outside its limits.
    void requestSetpoint(const Configuration& q);
    void sendSetpoint();
    void emergencyStop();
    devices::Device* drive() const;
    Configuration m_pendingSetpoint;
    bool m_havePendingSetpoint = false;
    QAction* m_followAction = nullptr;
    QAction* m_goAction = nullptr;
    QLabel* m_motionLabel = nullptr;
    QLabel* m_rateLabel = nullptr;
    QLabel* m_latencyLabel = nullptr;
    QLabel* m_skipLabel = nullptr;
    QLabel* m_sourceLabel = nullptr;
    QLabel* m_statusLabel = nullptr;
};

}  // namespace ctr::gui
