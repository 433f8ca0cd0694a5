#include "session_recorder.h"

#include <QDir>
#include <QFile>
#include <QMetaObject>

#include <algorithm>
#include <chrono>

#include "ctr/devices/drive.h"
#include "ctr/reestimate.h"
#include "estimator_worker.h"
#include "record_tap.h"
#include "rig_runner.h"

namespace ctr::pipeline {

namespace {
constexpr auto kIdleSleep = std::chrono::milliseconds(2);
}

session::EstimatorDescription describeSettings(const WorkerSettings& s, double sampleRateHz) {
    session::EstimatorDescription d;
    d.model = toString(s.model);
    d.scheme = toString(s.estimator.scheme);
    d.links = s.estimator.linksPerSegment;
    d.gravity = s.estimator.gravity;
    d.filterOn = s.filterOn;
    d.filterOrder = s.filterOrder;
    d.filterCutoffHz = s.filterCutoffHz;
    d.sampleRateHz = sampleRateHz;
    return d;
}

WorkerSettings workerSettingsFrom(const session::EstimatorDescription& d) {
    const SamplePipelineOptions po = session::pipelineOptionsOf(d);  // the one mapping of the names
    WorkerSettings s;
    s.model = po.model;
    s.estimator.scheme = po.estimator.scheme;
    s.estimator.linksPerSegment = po.estimator.linksPerSegment;
    s.estimator.gravity = po.estimator.gravity;
    s.filterOn = po.filter.on;
    s.filterOrder = po.filter.order;
    s.filterCutoffHz = po.filter.cutoffHz;
    return s;
}

session::SessionInfo describeRun(const EstimatorWorker& worker, const RigRunner* rig,
                                 const std::string& rigName, const std::string& version,
                                 const std::string& notes) {
    session::SessionInfo info;
    info.ctrsenseVersion = version;
    info.notes = notes;
    info.robot = worker.robot();
    info.rigName = rigName;
    const devices::Device* source = nullptr;
    if (rig) {
        for (int i = 0; i < rig->count(); ++i) {
            const RigDeviceStatus& st = rig->status(i);
            session::DeviceDescription d{st.name.toStdString(), st.uri.toStdString(), st.kind.toStdString(), {}};
            for (const devices::RigRole role : st.roles) d.roles.emplace_back(devices::toString(role));
            info.devices.push_back(std::move(d));
        }
        source = rig->deviceWithRole(devices::RigRole::Wrench);
    }
    info.estimator = describeSettings(worker.settings(), source ? source->nominalSampleRateHz() : 0.0);
    info.correspondence = defaultCorrespondence();  // the paper's 15 markers, 5 mm apart
    return info;
}

SessionRecorder::SessionRecorder(EstimatorWorker& worker, QObject* parent)
    : QObject(parent), m_worker(worker) {}

SessionRecorder::~SessionRecorder() { stop(); }

bool SessionRecorder::start(const QString& dir, session::SessionInfo info, const Options& options,
                            QString* error) {
    if (isRecording()) {
        if (error) *error = QStringLiteral("a recording is already running");
        return false;
    }
    m_startNs = steadyNowNs();
    info.startSteadyNs = m_startNs;
    info.startUtc = session::utcNow();
    session::SessionWriter::Options wo;
    wo.estimates = options.estimates;
    wo.commanded = options.drive != nullptr;
    try {
        m_writer = std::make_unique<session::SessionWriter>(QFile::encodeName(dir).toStdString(), info, wo);
        RecordTapOptions to;
        to.estimates = options.estimates;
        m_tap = std::make_unique<RecordTap>(to);
    } catch (const std::exception& e) {
        if (error) *error = QString::fromLocal8Bit(e.what());
        m_writer.reset();
        return false;
    }
    m_drive = options.drive;
    {
        std::lock_guard lock(m_statusMutex);
        m_status = Status{};
        m_status.recording = true;
        m_status.dir = dir;
    }
    {
        std::lock_guard lock(m_eventMutex);
        m_events.clear();
        // A tare already in force is the session's first tare, at the sample it was applied
        // after (before the start: t < 0), so a replay and a re-estimation apply it to every
        // recorded sample, as the operator saw them.
        // (One applied after the start is the GUI's tare event, MainWindow::onTareApplied.)
        if (const EstimatorWorker::TareInForce tare = m_worker.tareInForce(); tare.set && tare.sinceHostNs <= m_startNs)
            m_events.push_back({tare.sinceHostNs, "tare", "estimator",
                                "tare in force when recording started (base frame, N and N·m)", true, tare.tare_B});
        m_events.push_back({m_startNs, "start", "recorder", "recording started", false, {}});
    }
    if (options.initialConfiguration)
        m_writer->appendConfiguration(m_startNs, -1, *options.initialConfiguration, nullptr);
    m_stop.store(false);
    m_worker.setRecordTap(m_tap.get());
    m_thread = std::thread([this] { run(); });
    return true;
}

SessionRecorder::Status SessionRecorder::stop() {
    if (!m_thread.joinable()) return status();
    // The worker lets go first: after this it never touches the tap, and what is queued is all.
    m_worker.setRecordTap(nullptr);
    addEvent(QStringLiteral("stop"), QStringLiteral("recorder"), QStringLiteral("recording stopped"));
    m_stop.store(true);
    m_thread.join();
    Status s = status();
    std::lock_guard lock(m_statusMutex);
    m_status.recording = false;
    s.recording = false;
    m_tap.reset();
    m_writer.reset();
    return s;
}

void SessionRecorder::addEvent(const QString& kind, const QString& source, const QString& message,
                               const Wrench* values, std::int64_t hostNs) {
    Event e{hostNs != 0 ? hostNs : steadyNowNs(), kind.toStdString(), source.toStdString(), message.toStdString(), values != nullptr,
            values ? *values : Wrench{}};
    std::lock_guard lock(m_eventMutex);
    m_events.push_back(std::move(e));
}

SessionRecorder::Status SessionRecorder::status() const {
    std::lock_guard lock(m_statusMutex);
    Status s = m_status;
    if (s.recording) s.elapsedS = static_cast<double>(steadyNowNs() - m_startNs) * 1e-9;
    return s;
}

bool SessionRecorder::drainOnce(bool writing) noexcept {
    session::SessionWriter& w = *m_writer;
    bool any = false;
    WrenchRecord wr;
    while (m_tap->wrenches().tryPop(wr)) {
        any = true;
        if (!writing) continue;
        WrenchSample s = wr.sample;
        s.hostNs = wr.acquiredNs();
        w.appendWrench(s);
    }
    ConfigurationRecord cr;
    std::optional<Configuration> cmd;
    bool cmdRead = false;
    while (m_tap->configurations().tryPop(cr)) {
        any = true;
        if (!writing || !cr.used || cr.refused) continue;
        const std::int64_t ns = cr.sample.hostNs != 0 ? cr.sample.hostNs : cr.takenNs;
        const Configuration* commanded = nullptr;
        if (cr.hasCommanded) {
            commanded = &cr.commanded;
        } else if (m_drive) {
            // The set-point now: one read per drained batch (the drive's getter takes its lock).
            if (!cmdRead) {
                cmd = m_drive->commandedConfiguration();
                cmdRead = true;
            }
            commanded = cmd ? &*cmd : nullptr;
        }
        w.appendConfiguration(ns, cr.sample.sequence, cr.sample.q, commanded);
    }
    MarkerRecord mr;
    while (m_tap->markers().tryPop(mr)) {
        any = true;
        if (!writing) continue;
        MarkerFrame f = mr.frame;
        if (f.hostNs == 0) f.hostNs = mr.takenNs;
        w.appendMarkers(f);
    }
    if (m_tap->recordsEstimates()) {
        EstimateRecord er;
        while (m_tap->estimates().tryPop(er)) {
            any = true;
            if (!writing) continue;
            Pose tip;
            tip.p = er.p_B;
            tip.R = er.R_B;
            w.appendEstimate(er.hostNs, tip, er.status);
        }
    }
    {
        std::lock_guard lock(m_eventMutex);
        m_eventsTaken.swap(m_events);
    }
    for (const Event& e : m_eventsTaken) {
        if (writing) w.appendEvent(e.ns, e.kind, e.source, e.message, e.hasValues ? &e.values : nullptr);
    }
    m_eventsTaken.clear();
    return any;
}

void SessionRecorder::run() noexcept {
    bool reported = false;
    while (true) {
        const bool stopping = m_stop.load();
        const bool writing = !m_writer->failed();
        const bool any = drainOnce(writing);
        if (writing) m_writer->pump(steadyNowNs());
        if (stopping) break;  // the tap was detached before m_stop: the drain above was the last
        const auto c = m_writer->counts();
        {
            std::lock_guard lock(m_statusMutex);
            m_status.wrenchRows = c.wrench;
            m_status.configRows = c.config;
            m_status.markerRows = c.markers;
            m_status.estimateRows = c.estimates;
            m_status.eventRows = c.events;
            m_status.bytes = c.bytes;
            m_status.lost = m_tap->lost();
            if (m_writer->failed() && !m_status.failed) {
                m_status.failed = true;
                m_status.error = QString::fromLocal8Bit(m_writer->error().c_str());
            }
        }
        if (m_writer->failed() && !reported) {
            reported = true;
            const QString message = QString::fromLocal8Bit(m_writer->error().c_str()) +
                                    QStringLiteral(" (the recording stopped; what was written is kept)");
            QMetaObject::invokeMethod(this, [this, message] { emit failed(message); }, Qt::QueuedConnection);
        }
        if (!any) std::this_thread::sleep_for(kIdleSleep);
    }
    m_writer->close();
    const auto c = m_writer->counts();
    std::lock_guard lock(m_statusMutex);
    m_status.wrenchRows = c.wrench;
    m_status.configRows = c.config;
    m_status.markerRows = c.markers;
    m_status.estimateRows = c.estimates;
    m_status.eventRows = c.events;
    m_status.bytes = c.bytes;
    m_status.lost = m_tap->lost();
    m_status.elapsedS = static_cast<double>(steadyNowNs() - m_startNs) * 1e-9;
    if (m_writer->failed() && !m_status.failed) {
        m_status.failed = true;
        m_status.error = QString::fromLocal8Bit(m_writer->error().c_str());
    }
}

}  // namespace ctr::pipeline
