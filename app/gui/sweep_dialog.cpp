#include "sweep_dialog.h"

#include <QDateTime>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QVBoxLayout>

#include "ctr/devices/drive.h"
#include "estimator_worker.h"

namespace ctr::gui {

namespace {

QString duration(double s) {
    if (s < 120) return QStringLiteral("%1 s").arg(s, 0, 'f', 0);
    if (s < 7200) return QStringLiteral("%1 min").arg(s / 60, 0, 'f', 1);
    return QStringLiteral("%1 h").arg(s / 3600, 0, 'f', 2);
}

}  // namespace

SweepDialog::SweepDialog(Context context, QWidget* parent)
    : QDialog(parent), m_context(std::move(context)) {
    setWindowTitle(QStringLiteral("Sweep"));
    setObjectName(QStringLiteral("sweepDialog"));
    setWindowModality(Qt::WindowModal);
    auto* form = new QFormLayout;
    auto* planRow = new QHBoxLayout;
    m_planPath = new QLineEdit;
    m_planPath->setObjectName(QStringLiteral("sweep.plan"));
    m_planPath->setReadOnly(true);
    auto* browse = new QPushButton(QStringLiteral("Plan..."));
    connect(browse, &QPushButton::clicked, this, &SweepDialog::choosePlan);
    planRow->addWidget(m_planPath);
    planRow->addWidget(browse);
    form->addRow(QStringLiteral("Plan"), planRow);
    m_summary = new QLabel(QStringLiteral("no plan loaded"));
    m_summary->setObjectName(QStringLiteral("sweep.summary"));
    m_summary->setWordWrap(true);
    form->addRow(QStringLiteral("Size"), m_summary);
    m_folder = new QLineEdit(QDir(m_context.sessionsFolder)
                                 .filePath(QStringLiteral("sweep-") +
                                           QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd-HHmmss"))));
    m_folder->setObjectName(QStringLiteral("sweep.folder"));
    m_folder->setToolTip(QStringLiteral("The session folder (must not exist, or be empty): the "
                                        "streams of the whole run, and holds.csv"));
    form->addRow(QStringLiteral("Session folder"), m_folder);

    m_progress = new QProgressBar;
    m_progress->setObjectName(QStringLiteral("sweep.progress"));
    m_progress->setRange(0, 1);
    m_progress->setValue(0);
    m_progress->setFormat(QStringLiteral("%v / %m holds"));
    m_status = new QLabel(QStringLiteral("idle"));
    m_status->setObjectName(QStringLiteral("sweep.status"));
    m_status->setWordWrap(true);
    m_log = new QPlainTextEdit;
    m_log->setObjectName(QStringLiteral("sweep.log"));
    m_log->setReadOnly(true);
    m_log->setMaximumBlockCount(2000);

    auto* buttons = new QHBoxLayout;
    m_start = new QPushButton(QStringLiteral("Start"));
    m_pause = new QPushButton(QStringLiteral("Pause"));
    m_resume = new QPushButton(QStringLiteral("Resume"));
    m_abort = new QPushButton(QStringLiteral("Abort"));
    m_start->setObjectName(QStringLiteral("sweep.start"));
    m_pause->setObjectName(QStringLiteral("sweep.pause"));
    m_resume->setObjectName(QStringLiteral("sweep.resume"));
    m_abort->setObjectName(QStringLiteral("sweep.abort"));
    m_pause->setToolTip(QStringLiteral("Finish the hold in progress, then stop before the next move "
                                       "(a move in progress is feed-held)"));
    m_abort->setToolTip(QStringLiteral("Stop the drive now; everything recorded is kept"));
    m_start->setAutoDefault(false);
    for (QPushButton* b : {m_start, m_pause, m_resume, m_abort}) buttons->addWidget(b);
    connect(m_start, &QPushButton::clicked, this, &SweepDialog::start);
    connect(m_pause, &QPushButton::clicked, this, &SweepDialog::pause);
    connect(m_resume, &QPushButton::clicked, this, &SweepDialog::resume);
    connect(m_abort, &QPushButton::clicked, this, &SweepDialog::abort);

    auto* layout = new QVBoxLayout(this);
    layout->addLayout(form);
    layout->addWidget(m_progress);
    layout->addWidget(m_status);
    layout->addWidget(m_log, 1);
    layout->addLayout(buttons);
    resize(640, 420);
    updateButtons();
}

SweepDialog::~SweepDialog() = default;

QString SweepDialog::summaryText() const {
    return m_summary->text();
}

QString SweepDialog::statusText() const {
    return m_status->text();
}

void SweepDialog::choosePlan() {
    const QString path = QFileDialog::getOpenFileName(this, QStringLiteral("Open sweep plan"), {},
                                                      QStringLiteral("Sweep plans (*.json);;All files (*)"));
    if (!path.isEmpty()) loadPlan(path);
}

bool SweepDialog::loadPlan(const QString& path) {
    m_planPath->setText(path);
    try {
        m_plan = loadSweepPlanFile(QFile::encodeName(path).toStdString());
    } catch (const std::exception& e) {
        m_plan.reset();
        m_summary->setText(QStringLiteral("refused: ") + QString::fromLocal8Bit(e.what()));
        updateButtons();
        return false;
    }
    const SweepPlan& p = *m_plan;
    QString shape;
    if (!p.grid.empty()) {
        QStringList sizes;
        for (const SweepGridAxis& a : p.grid) sizes << QString::number(a.values().size());
        shape = QStringLiteral("%1 grid of %2, %3")
                    .arg(sizes.join(QStringLiteral(" x ")))
                    .arg(QStringList([&] {
                             QStringList n;
                             for (const SweepGridAxis& a : p.grid) n << QString::fromStdString(a.dof);
                             return n;
                         }())
                             .join(QStringLiteral(", ")))
                    .arg(QString::fromLatin1(toString(p.order)));
    } else {
        shape = QStringLiteral("%1 listed configurations").arg(p.configurations.size());
    }
    const Configuration from = m_context.drive ? m_context.drive->commandedConfiguration()
                                               : Configuration::home(p.tubes);
    const double seconds = pipeline::estimateSweepSeconds(p, m_context.limits, from);
    QString text = QStringLiteral("%1 holds (%2%3); settle %4 s, average %5 s; about %6")
                       .arg(p.holdCount())
                       .arg(shape)
                       .arg(p.repeats > 1 ? QStringLiteral(", %1 passes").arg(p.repeats) : QString())
                       .arg(p.settleS)
                       .arg(p.averageS)
                       .arg(duration(seconds));
    if (m_context.drive) {
        const QString why = pipeline::SweepRunner::checkPlan(p, *m_context.drive, m_context.robot);
        if (!why.isEmpty()) text += QStringLiteral("\nnot valid on this rig: ") + why;
    }
    m_summary->setText(text);
    updateButtons();
    return true;
}

void SweepDialog::start() {
    if (!m_plan || (m_runner && m_runner->isRunning())) return;
    if (!m_context.worker || !m_context.drive) {
        m_status->setText(QStringLiteral("refused: the rig has no drive"));
        return;
    }
    if (m_context.worker->recordTap()) {
        m_status->setText(QStringLiteral("refused: a recording is running (File > Record): stop it first"));
        return;
    }
    pipeline::SweepRunner::Setup setup;
    setup.worker = m_context.worker;
    setup.drive = m_context.drive;
    setup.follower = m_context.follower;
    setup.robot = m_context.robot;
    setup.dir = m_folder->text();
    setup.info = m_context.info;
    m_runner = std::make_unique<pipeline::SweepRunner>(*m_plan, setup);
    pipeline::SweepRunner* r = m_runner.get();
    m_progress->setRange(0, r->holdCount());
    m_progress->setValue(0);
    connect(r, &pipeline::SweepRunner::message, this, &SweepDialog::log);
    connect(r, &pipeline::SweepRunner::progress, this, [this](int done, int) { m_progress->setValue(done); });
    connect(r, &pipeline::SweepRunner::stateChanged, this, [this, r](int) {
        QString s = QString::fromLatin1(pipeline::SweepRunner::toString(r->state()));
        if (r->isRunning())
            s += QStringLiteral(": hold %1 of %2 (entry %3), %4 elapsed")
                     .arg(std::min(r->currentHold() + 1, r->holdCount()))
                     .arg(r->holdCount())
                     .arg(r->plan().entryOfHold(static_cast<std::size_t>(std::min(r->currentHold(), r->holdCount() - 1))))
                     .arg(duration(r->elapsedS()));
        m_status->setText(s);
        updateButtons();
    });
    connect(r, &pipeline::SweepRunner::finished, this, [this, r](bool aborted, const QString& reason) {
        m_status->setText(aborted ? QStringLiteral("aborted after %1 holds: %2").arg(r->holdsDone()).arg(reason)
                                  : QStringLiteral("finished: %1 holds in %2, recorded in %3")
                                        .arg(r->holdsDone())
                                        .arg(duration(r->elapsedS()))
                                        .arg(m_folder->text()));
        updateButtons();
    });
    QString why;
    if (!r->start(&why)) {
        m_status->setText(QStringLiteral("refused: ") + why);
        log(QStringLiteral("refused: ") + why);
    }
    updateButtons();
}

void SweepDialog::pause() {
    if (m_runner) m_runner->pause();
    updateButtons();
}

void SweepDialog::resume() {
    if (m_runner) m_runner->resume();
    updateButtons();
}

void SweepDialog::abort() {
    if (m_runner) m_runner->abort();
    updateButtons();
}

void SweepDialog::reject() {
    if (m_runner && m_runner->isRunning()) {
        m_status->setText(QStringLiteral("a sweep is running: abort it first"));
        return;
    }
    QDialog::reject();
}

void SweepDialog::updateButtons() {
    const bool running = m_runner && m_runner->isRunning();
    const bool paused = running && m_runner->state() == pipeline::SweepRunner::State::Paused;
    m_start->setEnabled(m_plan.has_value() && !running);
    m_pause->setEnabled(running && !paused && !m_runner->pauseRequested());
    m_resume->setEnabled(paused || (running && m_runner->pauseRequested()));
    m_abort->setEnabled(running);
    m_folder->setEnabled(!running);
}

void SweepDialog::log(const QString& line) {
    m_log->appendPlainText(QDateTime::currentDateTime().toString(QStringLiteral("HH:mm:ss.zzz  ")) + line);
    if (m_runner && m_runner->isRunning()) {
        m_status->setText(QString::fromLatin1(pipeline::SweepRunner::toString(m_runner->state())) +
                          QStringLiteral(": ") + line);
    }
    updateButtons();
}

}  // namespace ctr::gui
