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
#include <limits>
#include <mutex>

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
    std::atomic<std::size_t> done{0}, total{0};
    std::shared_ptr<session::SessionEvaluation> result;
    std::string error;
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
    if (m_thread) {
        // One run at a time: the old one is told to stop; its thread ends on its own and is
        // reaped in onThreadFinished, which starts nothing for a superseded run.
        m_run->cancel = true;
        m_thread->wait();
        onThreadFinished();
    }
    auto run = std::make_shared<Run>();
    m_run = run;
    const std::string dir = QFile::encodeName(m_dir).toStdString();
    m_thread = QThread::create([run, dir] {
        try {
            session::Session s(dir);
            if (!s.indexesComplete()) s.buildIndexes({}, false);  // review only: no sidecar
            session::RunControl control;
            control.cancel = &run->cancel;
            control.progress = [run](std::size_t done, std::size_t total) {
                run->done = done;
                run->total = total;
            };
            run->result = std::make_shared<session::SessionEvaluation>(session::evaluateSession(
                s, session::settingsOf(s), session::correspondenceOf(s.info()), std::nullopt, control));
        } catch (const std::exception& e) {
            run->error = e.what();
        }
    });
    m_thread->setObjectName("session-evaluation");
    // Only the current run's end is handled: a superseded one was reaped by evaluate().
    QThread* thread = m_thread;
    connect(thread, &QThread::finished, this, [this, thread] {
        if (thread == m_thread) onThreadFinished();
    });
    m_progress->setValue(0);
    m_progress->setVisible(true);
    m_cancel->setVisible(true);
    m_status->setText(tr("Evaluating against the markers..."));
    m_poll.start();
    m_thread->start(QThread::LowPriority);
}

void SessionEvaluationPanel::cancel() {
    if (m_run) m_run->cancel = true;
}

void SessionEvaluationPanel::pollProgress() {
    if (!m_run) return;
    const std::size_t total = m_run->total;
    if (total > 0) m_progress->setValue(static_cast<int>(1000.0 * static_cast<double>(m_run->done) / static_cast<double>(total)));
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

}  // namespace ctr::gui
