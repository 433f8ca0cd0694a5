#pragma once
/// The Sweep dialog (File > Sweep...; docs/sweep.md): load a plan, see its size and estimated
/// duration, run it on the rig's drive with start / pause / resume / abort, a progress bar, the
/// current entry and a log. The engine is pipeline::SweepRunner; the dialog only shows it.
/// Window-modal: the main window cannot replace the rig or the estimator under a run.

#include <QDialog>
#include <QList>
#include <QPointer>
#include <QString>

#include <memory>
#include <optional>

#include "ctr/devices/rig.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "ctr/sweep_plan.h"
#include "sweep_runner.h"

class QLabel;
class QLineEdit;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;

namespace ctr::devices {
class Device;
class DriveDevice;
}  // namespace ctr::devices

namespace ctr::pipeline {
class EstimatorWorker;
}

namespace ctr::gui {

class SweepDialog : public QDialog {
    Q_OBJECT

public:
    /// What the sweep runs on (the main window's rig; a test's devices).
    struct Context {
        pipeline::EstimatorWorker* worker = nullptr;
        devices::DriveDevice* drive = nullptr;
        devices::Device* follower = nullptr;  ///< pipeline::sweepFollower()
        Robot robot;
        QList<devices::DofLimits> limits;  ///< the rig's (the duration estimate)
        session::SessionInfo info;         ///< pipeline::describeRun()
        QString sessionsFolder;            ///< where "sweep-<time>" folders go
    };

    explicit SweepDialog(Context context, QWidget* parent = nullptr);
    ~SweepDialog() override;

    /// Reads a plan: the summary shows its size and duration, or the error (file, field).
    bool loadPlan(const QString& path);
    /// The run (null before the first start).
    pipeline::SweepRunner* runner() const { return m_runner.get(); }
    QString summaryText() const;
    QString statusText() const;

public slots:
    void start();
    void pause();
    void resume();
    void abort();
    /// Esc / close: refused while a sweep runs (abort first).
    void reject() override;

private:
    void choosePlan();
    void updateButtons();
    void log(const QString& line);

    Context m_context;
    std::optional<SweepPlan> m_plan;
    std::unique_ptr<pipeline::SweepRunner> m_runner;
    QLineEdit* m_planPath = nullptr;
    QLabel* m_summary = nullptr;
    QLineEdit* m_folder = nullptr;
    QProgressBar* m_progress = nullptr;
    QLabel* m_status = nullptr;
    QPlainTextEdit* m_log = nullptr;
    QPushButton *m_start = nullptr, *m_pause = nullptr, *m_resume = nullptr, *m_abort = nullptr;
};

}  // namespace ctr::gui
