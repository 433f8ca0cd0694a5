#include "sweep_runner.h"

#include <QDir>

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "ctr/devices/device.h"
#include "ctr/samples.h"
#include "ctr/devices/drive.h"
#include "estimator_worker.h"
#include "rig_runner.h"

namespace ctr::pipeline {

namespace {

constexpr int kPollMs = 10;

double valueOf(const Configuration& q, const devices::Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

QString text(const std::string& s) {
    return QString::fromStdString(s);
}

void appendNumber(std::string& out, double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

std::int64_t seconds(double s) {
    return static_cast<std::int64_t>(std::llround(s * 1e9));
}

int milliseconds(double s) {
    return static_cast<int>(std::min(std::ceil(s * 1e3), 2.0e9));
}

}  // namespace

std::vector<std::string> holdsHeader(int tubes) {
    std::vector<std::string> h{"t_start", "t_end"};
    for (int i = 1; i <= tubes; ++i) {
        h.push_back("alpha_" + std::to_string(i));
        h.push_back("beta_" + std::to_string(i));
    }
    for (int i = 1; i <= tubes; ++i) {
        h.push_back("cmd_alpha_" + std::to_string(i));
        h.push_back("cmd_beta_" + std::to_string(i));
    }
    for (const char* c : {"fx", "fy", "fz", "mx", "my", "mz"}) h.emplace_back(c);
    for (const char* c : {"std_fx", "std_fy", "std_fz", "std_mx", "std_my", "std_mz"}) h.emplace_back(c);
    for (const char* c : {"samples", "refused", "skipped", "hold", "entry", "pass"}) h.emplace_back(c);
    return h;
}

double estimateSweepSeconds(const SweepPlan& plan, const QList<devices::DofLimits>& limits,
                            const Configuration& start) {
    double total = plan.holdSeconds();
    Configuration from = start;
    for (std::size_t k = 0; k < plan.holdCount(); ++k) {
        const Configuration& to = plan.configurations[plan.entryOfHold(k)];
        double move = 0;
        for (const devices::DofLimits& l : limits) {
            if (l.dof.tube > to.tubeCount || from.tubeCount != to.tubeCount || !(l.maxSpeed > 0)) continue;
            move = std::max(move, std::abs(valueOf(to, l.dof) - valueOf(from, l.dof)) / l.maxSpeed);
        }
        total += move;
        from = to;
    }
    return total;
}

devices::Device* sweepFollower(const RigRunner& rig) {
    devices::Device* source = rig.deviceWithRole(devices::RigRole::Wrench);
    devices::Device* drive = rig.deviceWithRole(devices::RigRole::Drive);
    if (!source || !drive || source == drive) return nullptr;
    if (qobject_cast<devices::DriveDevice*>(source)) return nullptr;
    if (!(source->capabilities() & devices::Capability::ConfigurationSetpoint)) return nullptr;
    return source;
}

const char* SweepRunner::toString(State s) {
    switch (s) {
        case State::Idle:
            return "idle";
        case State::Moving:
            return "moving";
        case State::Settling:
            return "holding";
        case State::Paused:
            return "paused";
        case State::Finished:
            return "finished";
        case State::Aborted:
            return "aborted";
    }
    return "unknown";
}

SweepRunner::SweepRunner(SweepPlan plan, Setup setup, QObject* parent)
    : QObject(parent), m_plan(std::move(plan)), m_setup(std::move(setup)), m_drive(m_setup.drive) {
    m_timer.setSingleShot(true);
    connect(&m_timer, &QTimer::timeout, this, &SweepRunner::onTimeout);
    m_poll.setInterval(kPollMs);
    connect(&m_poll, &QTimer::timeout, this, &SweepRunner::onPoll);
}

SweepRunner::~SweepRunner() {
    if (isRunning()) abort(QStringLiteral("the sweep was destroyed"));
}

QString SweepRunner::checkPlan(const SweepPlan& plan, const devices::DriveDevice& drive,
                               const Robot& robot) {
    if (plan.configurations.empty()) return QStringLiteral("the plan has no configuration");
    if (plan.tubes != robot.tubeCount()) {
        return QStringLiteral("the plan is for %1 tubes, the robot has %2")
            .arg(plan.tubes)
            .arg(robot.tubeCount());
    }
    if (plan.tubes != drive.tubeCount()) {
        return QStringLiteral("the plan is for %1 tubes, the drive has %2")
            .arg(plan.tubes)
            .arg(drive.tubeCount());
    }
    const QList<devices::Dof> mapped = drive.mappedDofs();
    const Configuration commanded = drive.commandedConfiguration();
    for (std::size_t e = 0; e < plan.configurations.size(); ++e) {
        const Configuration& q = plan.configurations[e];
        const QString entry =
            QStringLiteral("entry %1 (%2)").arg(e).arg(text(describeConfiguration(q)));
        // The drive's own checks, in its order: state, tube count, finiteness, limits, rules.
        QString why = drive.checkSetpoint(q);
        if (why.isEmpty()) {
            const ConfigCheck c = checkConfiguration(robot, q);
            if (!c.ok()) why = text(describe(c, robot, q));
        }
        if (why.isEmpty()) {
            // A DOF the drive does not move keeps its commanded value: the plan would record a
            // configuration the tubes never reach.
            for (int t = 1; t <= q.tubeCount && why.isEmpty(); ++t) {
                for (const auto kind : {devices::Dof::Kind::Alpha, devices::Dof::Kind::Beta}) {
                    const devices::Dof dof{kind, t};
                    if (mapped.contains(dof)) continue;
                    if (valueOf(q, dof) != valueOf(commanded, dof)) {
                        why = QStringLiteral("%1 = %2, but the drive does not move %1 (it stays at %3)")
                                  .arg(text(dof.name()))
                                  .arg(valueOf(q, dof))
                                  .arg(valueOf(commanded, dof));
                        break;
                    }
                }
            }
        }
        if (!why.isEmpty()) return entry + QStringLiteral(": ") + why;
    }
    return {};
}

bool SweepRunner::start(QString* error) {
    const auto fail = [error](const QString& why) {
        if (error) *error = why;
        return false;
    };
    if (m_state != State::Idle) return fail(QStringLiteral("the sweep has already run"));
    if (!m_setup.worker) return fail(QStringLiteral("no estimator"));
    if (!m_drive) return fail(QStringLiteral("the rig has no drive"));
    if (!m_setup.worker->isRunning()) return fail(QStringLiteral("the estimator is not running"));
    if (const QString why = checkPlan(m_plan, *m_drive, m_setup.robot); !why.isEmpty())
        return fail(QStringLiteral("plan refused before any move: ") + why);

    m_recorder = std::make_unique<SessionRecorder>(*m_setup.worker);
    SessionRecorder::Options ro;
    ro.estimates = m_setup.estimates;
    ro.drive = m_drive;
    const auto actual = m_drive->actualConfiguration();
    ro.initialConfiguration = actual ? actual->q : m_drive->commandedConfiguration();
    QString why;
    if (!m_recorder->start(m_setup.dir, m_setup.info, ro, &why)) {
        m_recorder.reset();
        return fail(why);
    }
    try {
        m_sessionStartNs = session::readSessionJson(QFile::encodeName(m_setup.dir).toStdString()).startSteadyNs;
    } catch (const std::exception& e) {
        m_recordStatus = m_recorder->stop();
        m_recorder.reset();
        return fail(QString::fromLocal8Bit(e.what()));
    }
    m_holdsFile.setFileName(QDir(m_setup.dir).filePath(QString::fromLatin1(kHoldsCsv)));
    std::string header;
    for (const std::string& c : holdsHeader(m_plan.tubes)) header += (header.empty() ? "" : ",") + c;
    header += '\n';
    if (!m_holdsFile.open(QIODevice::WriteOnly | QIODevice::NewOnly) ||
        m_holdsFile.write(header.data(), static_cast<qint64>(header.size())) !=
            static_cast<qint64>(header.size()) ||
        !m_holdsFile.flush()) {
        const QString reason = m_holdsFile.fileName() + QStringLiteral(": ") + m_holdsFile.errorString();
        m_holdsFile.close();
        m_recordStatus = m_recorder->stop();
        m_recorder.reset();
        return fail(reason);
    }

    m_context = std::make_unique<QObject>();
    QObject* ctx = m_context.get();
    devices::DriveDevice* d = m_drive;
    // Emitted on this thread inside moveTo() when the drive refuses: direct.
    connect(
        d, &devices::DriveDevice::setpointRejected, ctx,
        [this](devices::SetpointId, const QString& reason) {
            if (m_submitting) m_rejected = reason;
        },
        Qt::DirectConnection);
    connect(d, &devices::DriveDevice::setpointReached, ctx, [this](devices::SetpointId id) { onReached(id); });
    connect(d, &devices::DriveDevice::setpointCancelled, ctx,
            [this](devices::SetpointId id, const QString& reason) {
                if (id != m_activeId || !isRunning()) return;
                if (m_state == State::Moving || m_pausedWhileMoving) {
                    const QString trouble = driveTrouble();
                    abort(!trouble.isEmpty() ? trouble
                                             : holdLabel() + QStringLiteral(": the move was cancelled: ") + reason);
                }
            });
    // The drive's state or motion state went wrong (an alarm, an error, a disconnect).
    const auto check = [this] {
        if (!isRunning()) return;
        if (const QString trouble = driveTrouble(); !trouble.isEmpty()) abort(trouble);
    };
    connect(d, &devices::DriveDevice::motionStateChanged, ctx, check);
    connect(d, &devices::Device::stateChanged, ctx, check);
    connect(d, &QObject::destroyed, ctx, [this] {
        if (isRunning()) abort(QStringLiteral("the drive was removed"));
    });
    connect(m_recorder.get(), &SessionRecorder::failed, ctx,
            [this](const QString& m) { abort(QStringLiteral("recording: ") + m); });

    m_startNs = steadyNowNs();
    m_recorder->addEvent(QStringLiteral("note"), QStringLiteral("sweep"),
                         QStringLiteral("sweep started: %1 holds, settle %2 s, average %3 s")
                             .arg(holdCount())
                             .arg(m_plan.settleS)
                             .arg(m_plan.averageS));
    beginMove();
    return true;
}

QString SweepRunner::driveTrouble() const {
    if (!m_drive) return QStringLiteral("the drive was removed");
    const QString last = m_drive->lastError();
    const QString why = last.isEmpty() ? QString() : QStringLiteral(": ") + last;
    if (m_drive->state() != devices::DeviceState::Running)
        return QStringLiteral("the drive is %1").arg(QString::fromLatin1(devices::toString(m_drive->state()))) + why;
    if (m_drive->motionState() == devices::MotionState::Alarm) return QStringLiteral("the drive is in alarm") + why;
    return {};
}

QString SweepRunner::holdLabel() const {
    const int total = holdCount();
    const int k = std::min(m_next, total - 1);
    return QStringLiteral("hold %1/%2 (entry %3)")
        .arg(k + 1)
        .arg(total)
        .arg(m_plan.entryOfHold(static_cast<std::size_t>(k)));
}

void SweepRunner::setState(State s) {
    if (m_state == s) return;
    m_state = s;
    emit stateChanged(static_cast<int>(s));
}

void SweepRunner::beginMove() {
    if (!isRunning() && m_state != State::Idle) return;
    if (m_next >= holdCount()) {
        endRun(false, {});
        return;
    }
    if (m_pauseRequested) {
        m_pausedWhileMoving = false;
        setState(State::Paused);
        emit message(QStringLiteral("paused before %1").arg(holdLabel()));
        return;
    }
    const Configuration& target = m_plan.configurations[m_plan.entryOfHold(static_cast<std::size_t>(m_next))];
    m_rejected.clear();
    m_submitting = true;
    const devices::SetpointId id = m_drive->moveTo(target);
    m_submitting = false;
    if (!m_rejected.isEmpty()) {
        // The state of the drive changed since the check (an alarm, a disconnect).
        setState(State::Moving);
        const QString trouble = driveTrouble();
        abort(!trouble.isEmpty() ? trouble : holdLabel() + QStringLiteral(": the drive refused the move: ") + m_rejected);
        return;
    }
    m_activeId = id;
    setState(State::Moving);
    emit message(holdLabel() + QStringLiteral(": moving to ") + text(describeConfiguration(target)));
    m_timer.start(milliseconds(m_plan.moveTimeoutS));
}

void SweepRunner::onReached(qint64 id) {
    if (id != m_activeId || !(m_state == State::Moving || m_pausedWhileMoving)) return;
    m_timer.stop();
    if (m_pausedWhileMoving) {
        // Reached as the pause came: record this hold, then pause.
        m_pausedWhileMoving = false;
        m_pauseRequested = true;
    }
    const Configuration& target = m_plan.configurations[m_plan.entryOfHold(static_cast<std::size_t>(m_next))];
    if (m_setup.follower) m_setup.follower->setConfigurationSetpoint(target);
    WrenchWindowRequest r;
    r.id = ++m_windowId;
    r.fromNs = steadyNowNs() + seconds(m_plan.settleS);
    r.toNs = r.fromNs + seconds(m_plan.averageS);
    if (!m_setup.worker->wrenchWindows().request(r)) {
        abort(holdLabel() + QStringLiteral(": the estimator has too many averaging windows waiting"));
        return;
    }
    setState(State::Settling);
    m_timer.start(milliseconds(m_plan.settleS + m_plan.averageS + m_setup.windowGraceS));
    m_poll.start();
}

void SweepRunner::onPoll() {
    WrenchWindowResult r;
    while (m_setup.worker->wrenchWindows().tryTake(r)) {
        if (r.id == m_windowId && m_state == State::Settling) {
            completeHold(r);
            return;
        }
    }
}

void SweepRunner::onTimeout() {
    if (m_state == State::Moving) {
        abort(holdLabel() + QStringLiteral(": the drive did not report the move done within %1 s")
                                .arg(m_plan.moveTimeoutS));
    } else if (m_state == State::Settling) {
        abort(holdLabel() +
              QStringLiteral(": no wrench sample closed the averaging window within %1 s of its "
                             "end (is the sensor silent?)")
                  .arg(m_setup.windowGraceS));
    }
}

void SweepRunner::completeHold(const WrenchWindowResult& r) {
    m_timer.stop();
    m_poll.stop();
    if (r.samples == 0) {
        abort(holdLabel() + QStringLiteral(": no wrench sample was accepted in the averaging window "
                                           "(%1 refused by the gate, %2 skipped)")
                                .arg(r.refused)
                                .arg(r.skipped));
        return;
    }
    SweepHold h;
    h.index = m_next;
    h.entry = static_cast<int>(m_plan.entryOfHold(static_cast<std::size_t>(m_next)));
    h.pass = m_next / static_cast<int>(m_plan.configurations.size());
    h.tStartS = session::sessionTime(r.firstNs, m_sessionStartNs);
    h.tEndS = session::sessionTime(r.lastNs, m_sessionStartNs);
    h.target = m_plan.configurations[static_cast<std::size_t>(h.entry)];
    const auto actual = m_drive->actualConfiguration();
    h.actual = actual ? actual->q : m_drive->commandedConfiguration();
    h.mean_B = Wrench::fromVec6(r.mean_B);
    h.std_B = Wrench::fromVec6(r.std_B);
    h.samples = r.samples;
    h.refused = r.refused;
    h.skipped = r.skipped;
    QString why;
    if (!writeHold(h, &why)) {
        abort(why);
        return;
    }
    m_holds.push_back(h);
    m_recorder->addEvent(QStringLiteral("note"), QStringLiteral("sweep"),
                         holdLabel() + QStringLiteral(" recorded: %1 samples").arg(h.samples));
    ++m_next;
    emit progress(holdsDone(), holdCount());
    beginMove();
}

bool SweepRunner::writeHold(const SweepHold& h, QString* error) {
    std::string row;
    appendNumber(row, h.tStartS);
    row += ',';
    appendNumber(row, h.tEndS);
    for (const Configuration* q : {&h.actual, &h.target}) {
        for (int i = 0; i < m_plan.tubes; ++i) {
            const auto k = static_cast<std::size_t>(i);
            row += ',';
            appendNumber(row, q->alpha[k]);
            row += ',';
            appendNumber(row, q->beta[k]);
        }
    }
    for (const Wrench* w : {&h.mean_B, &h.std_B}) {
        const Vec6 v = w->toVec6();
        for (int i = 0; i < 6; ++i) {
            row += ',';
            appendNumber(row, v[i]);
        }
    }
    for (const int n : {h.samples, h.refused, h.skipped, h.index, h.entry, h.pass})
        row += ',' + std::to_string(n);
    row += '\n';
    // One row every few seconds: flushed and synced each, so a crash keeps every hold done.
    if (m_holdsFile.write(row.data(), static_cast<qint64>(row.size())) != static_cast<qint64>(row.size()) ||
        !m_holdsFile.flush() || ::fsync(m_holdsFile.handle()) != 0) {
        *error = m_holdsFile.fileName() + QStringLiteral(": cannot write: ") + m_holdsFile.errorString();
        return false;
    }
    return true;
}

void SweepRunner::pause() {
    if (m_state == State::Moving) {
        m_timer.stop();
        m_pausedWhileMoving = true;
        m_drive->feedHold();
        setState(State::Paused);
        emit message(holdLabel() + QStringLiteral(": paused while moving (feed hold)"));
    } else if (m_state == State::Settling) {
        m_pauseRequested = true;
        emit message(holdLabel() + QStringLiteral(": pausing after this hold"));
    }
}

void SweepRunner::resume() {
    if (m_state == State::Settling && m_pauseRequested) {
        m_pauseRequested = false;  // the pause had not begun yet
        return;
    }
    if (m_state != State::Paused) return;
    m_pauseRequested = false;
    if (m_pausedWhileMoving) {
        m_pausedWhileMoving = false;
        m_drive->resume();
        setState(State::Moving);
        emit message(holdLabel() + QStringLiteral(": resumed"));
        m_timer.start(milliseconds(m_plan.moveTimeoutS));
        return;
    }
    emit message(QStringLiteral("resumed"));
    setState(State::Moving);  // beginMove() needs a running state
    beginMove();
}

void SweepRunner::abort(const QString& reason) {
    if (!isRunning()) return;
    const bool moving = m_state == State::Moving || m_pausedWhileMoving;
    setState(State::Aborted);
    m_timer.stop();
    m_poll.stop();
    m_setup.worker->wrenchWindows().cancelThrough(m_windowId);
    // Stop the drive now (its base class cancels the set-point in progress).
    if (m_drive && m_drive->state() == devices::DeviceState::Running &&
        (moving || m_drive->motionState() == devices::MotionState::Moving ||
         m_drive->motionState() == devices::MotionState::Holding))
        m_drive->stopMotion();
    endRun(true, reason);
}

void SweepRunner::endRun(bool aborted, const QString& reason) {
    m_timer.stop();
    m_poll.stop();
    m_endNs = steadyNowNs();
    m_reason = aborted ? reason : QString();
    m_holdsFile.close();
    if (m_recorder) {
        m_recorder->addEvent(aborted ? QStringLiteral("error") : QStringLiteral("note"),
                             QStringLiteral("sweep"),
                             aborted ? QStringLiteral("sweep aborted after %1 of %2 holds: %3")
                                           .arg(holdsDone())
                                           .arg(holdCount())
                                           .arg(reason)
                                     : QStringLiteral("sweep finished: %1 holds").arg(holdsDone()));
        m_recordStatus = m_recorder->stop();
        m_recorder.reset();
    }
    m_context.reset();  // the drive's signals no longer reach this run
    setState(aborted ? State::Aborted : State::Finished);
    emit message(aborted ? QStringLiteral("aborted: ") + reason : QStringLiteral("finished"));
    emit finished(aborted, m_reason);
}

double SweepRunner::elapsedS() const {
    if (m_startNs == 0) return 0;
    const std::int64_t end = m_endNs != 0 ? m_endNs : steadyNowNs();
    return static_cast<double>(end - m_startNs) * 1e-9;
}

}  // namespace ctr::pipeline
