#include "session_evaluation.h"

#include <QFile>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenu>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QSplitter>
#include <QThread>
#include <QVBoxLayout>
#include <algorithm>
#include <filesystem>
#include <limits>
#include <mutex>

#include "ctr/estimator.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"
#include "session_dialogs.h"
#include "widgets/error_time_plot.h"
#include "widgets/marker_error_table.h"

namespace ctr::gui {

/// Shared by the worker thread and the GUI thread: the progress as atomics (read by the
/// poll timer), the cancel flag, and the result, written by the worker before it ends and read
/// by the GUI only after QThread::finished.
struct SessionEvaluationPanel::Run {
    std::atomic<bool> cancel{false};
    std::atomic<int> permille{0};        ///< the whole run's progress, 0..1000
    std::atomic<std::size_t> samples{0};  ///< re-estimated, for the status line
    std::function<void(Run&)> work;  ///< on the worker thread
    std::shared_ptr<session::SessionEvaluation> result;
    std::string error;
    // A comparison: its settings, label and estimate set.
    bool comparison = false;
    session::ReestimateSettings settings;
    QString label;
    std::string path;
    /// A phase of the run fills [from, to] of the one progress bar (a comparison: the
    /// re-estimation, then the evaluation), so the bar never starts over.
    session::RunControl control(double from = 0.0, double to = 1.0) {
        session::RunControl c;
        c.cancel = &cancel;
        c.progress = [this, from, to](std::size_t d, std::size_t t) {
            if (t == 0) return;
            const double f = from + (to - from) * std::min(1.0, static_cast<double>(d) / static_cast<double>(t));
            permille = std::max(permille.load(), static_cast<int>(1000.0 * f));
        };
        return c;
    }
};

SessionEvaluationPanel::SessionEvaluationPanel(QWidget* parent)
    : QWidget(parent), m_cursorT(std::numeric_limits<double>::quiet_NaN()) {
    auto* layout = new QVBoxLayout(this);
    auto* bar = new QHBoxLayout;
    m_status = new QLabel(tr("No session."), this);
    m_progress = new QProgressBar(this);
    m_progress->setRange(0, 1000);
    m_progress->setVisible(false);
    m_cancel = new QPushButton(tr("Cancel"), this);
    m_cancel->setVisible(false);
    bar->addWidget(m_status, 1);
    bar->addWidget(m_progress);
    bar->addWidget(m_cancel);
    layout->addLayout(bar);
    auto* split = new QSplitter(Qt::Vertical, this);
    m_table = new ui::MarkerErrorTable(split);
    m_plot = new ui::ErrorTimePlot(split);
    split->addWidget(m_table);
    split->addWidget(m_plot);
    layout->addWidget(split, 1);
    connect(m_cancel, &QPushButton::clicked, this, &SessionEvaluationPanel::cancel);
    connect(m_plot, &ui::ErrorTimePlot::seekRequested, this, &SessionEvaluationPanel::seekRequested);
    m_poll.setInterval(100);
    connect(&m_poll, &QTimer::timeout, this, &SessionEvaluationPanel::pollProgress);

    m_menu = new QMenu(tr("&Session"), this);
    m_menu->setObjectName("menu.session");
    m_menu->addAction(tr("&Markers"), this, &SessionEvaluationPanel::showRequested)->setObjectName("session.markers");
    m_menu->addAction(tr("&Registration..."), this, &SessionEvaluationPanel::openRegistration)
        ->setObjectName("session.registration");
    m_menu->addAction(tr("&Correspondence..."), this, &SessionEvaluationPanel::openCorrespondence)
        ->setObjectName("session.correspondence");
    m_menu->addAction(tr("Re-e&stimate..."), this, &SessionEvaluationPanel::openReestimate)
        ->setObjectName("session.reestimate");
    m_menu->addAction(tr("Re-&evaluate"), this, &SessionEvaluationPanel::evaluate)->setObjectName("session.evaluate");
    m_menu->setEnabled(false);
}

SessionEvaluationPanel::~SessionEvaluationPanel() {
    if (m_thread) {
        m_run->cancel = true;
        m_thread->wait();
        delete m_thread;
    }
}

void SessionEvaluationPanel::setSession(const QString& dir) {
    m_dir = dir;
    m_evaluation.reset();
    m_comparison.reset();
    m_comparisonSet.reset();
    m_comparisonSession.reset();
    m_table->setEvaluation(nullptr, {});
    m_plot->setEvaluation(nullptr, {});
    m_menu->setEnabled(!dir.isEmpty());
    if (dir.isEmpty()) {
        cancel();
        m_status->setText(tr("No session."));
        return;
    }
    if (!QFileInfo::exists(dir + "/" + session::kMarkersCsv)) {
        cancel();
        m_status->setText(tr("This session has no tracked markers (markers.csv): 'ctrsense-cli import' adds them."));
        return;
    }
    evaluate();
}

void SessionEvaluationPanel::evaluate() {
    if (m_dir.isEmpty()) return;
    auto run = std::make_shared<Run>();
    const std::string dir = QFile::encodeName(m_dir).toStdString();
    run->work = [dir](Run& r) {
        session::Session s(dir);
        if (!s.indexesComplete()) s.buildIndexes({}, false);  // review only: no sidecar
        r.result = std::make_shared<session::SessionEvaluation>(session::evaluateSession(
            s, session::settingsOf(s), session::correspondenceOf(s.info()), std::nullopt, r.control()));
    };
    startRun(run, tr("Evaluating against the markers..."));
}

void SessionEvaluationPanel::startRun(std::shared_ptr<Run> run, const QString& what) {
    if (m_thread) {
        // One run at a time: the old one is told to stop and reaped here.
        m_run->cancel = true;
        m_thread->wait();
        onThreadFinished();
    }
    m_run = run;
    m_thread = QThread::create([run] {
        try {
            run->work(*run);
        } catch (const std::exception& e) {
            run->error = e.what();
        }
    });
    m_thread->setObjectName("session-evaluation");
    // Only the current run's end is handled: a superseded one was reaped above.
    QThread* thread = m_thread;
    connect(thread, &QThread::finished, this, [this, thread] {
        if (thread == m_thread) onThreadFinished();
    });
    m_progress->setValue(0);
    m_progress->setVisible(true);
    m_cancel->setVisible(true);
    m_status->setText(what);
    m_poll.start();
    m_thread->start(QThread::LowPriority);
}

void SessionEvaluationPanel::cancel() {
    if (m_run) m_run->cancel = true;
}

void SessionEvaluationPanel::pollProgress() {
    if (!m_run) return;
    m_progress->setValue(m_run->permille);
}

void SessionEvaluationPanel::onThreadFinished() {
    if (!m_thread) return;  // reaped already (evaluate() waited for it)
    m_thread->wait();
    m_thread->deleteLater();
    m_thread = nullptr;
    m_poll.stop();
    m_progress->setVisible(false);
    m_cancel->setVisible(false);
    const std::shared_ptr<Run> run = m_run;
    if (!run->error.empty()) {
        m_status->setText(tr("Evaluation failed: %1").arg(QString::fromStdString(run->error)));
    } else if (run->result && run->result->run.cancelled) {
        m_status->setText(tr("Evaluation cancelled."));
    } else if (run->result && run->comparison) {
        try {
            m_comparisonSession = std::make_unique<session::Session>(QFile::encodeName(m_dir).toStdString());
            m_comparisonSet = std::make_unique<session::EstimateSet>(*m_comparisonSession, run->path, run->settings);
        } catch (const std::exception& e) {
            m_comparisonSet.reset();
            m_status->setText(tr("Estimate set not opened: %1").arg(QString::fromStdString(e.what())));
        }
        m_comparison = run->result;
        m_comparisonLabel = run->label;
        m_comparisonPath = QString::fromStdString(run->path);
        m_table->setComparison(m_comparison, run->label);
        m_plot->setComparison(m_comparison, run->label);
        m_table->setCursorTime(m_cursorT);
        if (m_comparisonSet)
            m_status->setText(tr("%1: %2 samples re-estimated into %3").arg(run->label).arg(run->samples.load()).arg(m_comparisonPath));
    } else if (run->result) {
        m_evaluation = run->result;
        const session::SessionEvaluation& e = *m_evaluation;
        m_table->setEvaluation(m_evaluation, tr("recorded settings"));
        m_plot->setEvaluation(m_evaluation, tr("recorded settings"));
        m_table->setCursorTime(m_cursorT);
        m_plot->setCursorTime(m_cursorT);
        QString text = tr("%1 marker frames (%2 without an estimate), %3 s")
                           .arg(e.t.size())
                           .arg(e.framesWithoutEstimate)
                           .arg(e.run.seconds, 0, 'f', 2);
        if (!e.run.warnings.empty()) text += tr("; %1 warnings").arg(e.run.warnings.size());
        m_status->setText(text);
    }
    emit evaluationFinished();
}

void SessionEvaluationPanel::setCursorTime(double t) {
    m_cursorT = t;
    m_table->setCursorTime(t);
    m_plot->setCursorTime(t);
}

QString SessionEvaluationPanel::statusText() const { return m_status->text(); }

void SessionEvaluationPanel::openRegistration() {
    if (m_dir.isEmpty()) return;
    try {
        const std::string dir = QFile::encodeName(m_dir).toStdString();
        session::Session s(dir);
        auto track = std::make_shared<session::ConfigurationTrack>(session::ConfigurationTrack::read(s));
        RegistrationDialog d(dir, [track](double t) { return track->at(t); }, this);
        connect(&d, &RegistrationDialog::saved, this, &SessionEvaluationPanel::evaluate);
        d.exec();
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("Registration"), QString::fromStdString(e.what()));
    }
}

void SessionEvaluationPanel::openCorrespondence() {
    if (m_dir.isEmpty()) return;
    try {
        CorrespondenceDialog d(QFile::encodeName(m_dir).toStdString(), this);
        if (d.exec() == QDialog::Accepted) evaluate();
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("Correspondence"), QString::fromStdString(e.what()));
    }
}

void SessionEvaluationPanel::openReestimate() {
    if (m_dir.isEmpty()) return;
    try {
        session::Session s(QFile::encodeName(m_dir).toStdString());
        ReestimateDialog d(session::settingsOf(s), s.wrench().firstT(), s.wrench().lastT(), this);
        if (d.exec() == QDialog::Accepted) startComparison(d.settings(), d.label());
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("Re-estimate"), QString::fromStdString(e.what()));
    }
}

void SessionEvaluationPanel::startComparison(const session::ReestimateSettings& settings, const QString& label) {
    if (m_dir.isEmpty()) return;
    auto run = std::make_shared<Run>();
    run->comparison = true;
    run->settings = settings;
    run->label = label;
    const std::string dir = QFile::encodeName(m_dir).toStdString();
    run->path = dir + "/reestimates/" + QFile::encodeName(label).toStdString() + ".csv";
    m_comparisonSet.reset();  // its file is about to be replaced
    m_comparisonSession.reset();
    run->work = [dir](Run& r) {
        session::Session s(dir);
        if (!s.indexesComplete()) s.buildIndexes({}, false);
        std::filesystem::create_directories(dir + "/reestimates");
        // The model at every sample, then only at the marker frames: most of the time.
        const session::ReestimateSummary sum = session::writeEstimates(s, r.settings, r.path, r.control(0.0, 0.9));
        if (sum.cancelled) {
            r.result = std::make_shared<session::SessionEvaluation>();
            r.result->run.cancelled = true;
            return;
        }
        const std::size_t samples = sum.samples;
        r.result = std::make_shared<session::SessionEvaluation>(session::evaluateSession(
            s, r.settings, session::correspondenceOf(s.info()), std::nullopt, r.control(0.9, 1.0)));
        r.samples = samples;
    };
    startRun(run, tr("Re-estimating (%1)...").arg(label));
}

bool SessionEvaluationPanel::comparisonBackboneAt(double t, Backbone& out) {
    if (!m_comparisonSet) return false;
    EstimateStatus status = EstimateStatus::Ok;
    double sampleT = 0;
    return m_comparisonSet->backboneAt(t, out, status, sampleT) && status == EstimateStatus::Ok;
}

}  // namespace ctr::gui
