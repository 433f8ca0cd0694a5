// ctrsense-cli's device commands (issue 9): devices (the plugins found), stream (run a rig's
// devices for a while, no estimator) and drive (one move of a drive). The devices' threads
// signal through queued connections, so these commands run a QCoreApplication event loop.
#include <QCoreApplication>
#include <QFile>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QJsonArray>
#include <QJsonObject>
#include <QMetaObject>
#include <QPluginLoader>
#include <QTimer>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "cli.h"
#include "ctr/devices/device.h"
#include "ctr/devices/device_factory.h"
#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/dof.h"
#include "ctr/devices/drive.h"
#include "ctr/devices/rig.h"
#include "ctr/devices/rig_devices.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "ctr/text.h"
#include "estimator_worker.h"
#include "rig_runner.h"
#include "session_recorder.h"
#include "ctr/sweep_plan.h"
#include "sweep_runner.h"

namespace ctr::cli {

namespace {

using devices::Capability;
using devices::Device;
using devices::DeviceFactory;
using devices::DeviceRegistry;
using devices::DeviceState;
using devices::Dof;
using devices::DriveDevice;
using devices::MotionState;
using devices::RigRole;
using devices::SetpointId;
using Options = std::map<std::string, std::string>;

/// A device that pushed nothing for this long while running is reported "silent" (as the
/// application's Devices dock does).
constexpr std::int64_t kSilentAfterNs = 500'000'000;
/// How often the stream command empties the devices' queues: 2 s of an 8 kHz sensor fit in its
/// queue, so 2 ms loses nothing to the consumer.
constexpr int kDrainIntervalMs = 2;
constexpr double kMaxSeconds = 7 * 24 * 3600.0;
constexpr double kDefaultDriveTimeoutSeconds = 60.0;

Options toMap(const std::vector<std::pair<std::string, std::string>>& v) {
    return Options(v.begin(), v.end());
}

QString qs(const std::string& s) {
    return QString::fromStdString(s);
}

std::string ss(const QString& s) {
    return s.toStdString();
}

/// The application object the devices' queued signals need (one per process).
QCoreApplication& coreApplication() {
    if (QCoreApplication* app = QCoreApplication::instance()) return *app;
    static int argc = 1;
    static char name[] = "ctrsense-cli";
    static char* argv[] = {name, nullptr};
    static QCoreApplication app(argc, argv);
    return app;
}

/// The plugins of DeviceRegistry::defaultSearchPaths() (CTRSENSE_PLUGIN_PATH, then the
/// application's plugins folders); every file it rejected is a warning on `err`.
void scanPlugins(DeviceRegistry& registry, std::ostream& err) {
    coreApplication();
    registry.scanDefaultPaths();
    for (const QString& e : registry.errors()) err << "ctrsense-cli: warning: " << ss(e) << '\n';
    registry.clearErrors();
}

/// A positive number of seconds, "S" or "Ss".
double parseDuration(std::string_view text, const std::string& what) {
    std::string_view number = text;
    if (!number.empty() && number.back() == 's') number.remove_suffix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), v);
    if (number.empty() || ec != std::errc() || end != number.data() + number.size())
        throw UsageError(what + ": expected a number of seconds, got " + quoteExcerpt(text));
    if (!(std::isfinite(v) && v > 0 && v <= kMaxSeconds))
        throw UsageError(what + ": must be > 0 and at most " + formatShort(kMaxSeconds) +
                         " s, got " + quoteExcerpt(text));
    return v;
}

// JSON text, written by hand: keys in the documented order, numbers in their shortest exact
// form (appendNumber), NaN and infinity as null.
void appendJsonNumber(std::string& out, double v) {
    if (std::isfinite(v))
        appendNumber(out, v);
    else
        out += "null";
}

void appendJsonString(std::string& out, std::string_view text) {
    out += '"';
    for (const char c : text) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (u < 0x20) {
            static const char hex[] = "0123456789abcdef";
            out += "\\u00";
            out += hex[u >> 4];
            out += hex[u & 0xf];
        } else {
            out += c;
        }
    }
    out += '"';
}

/// --drive URI: the drive role goes to a device made from `uri`; a device left without roles
/// leaves the rig (the stream and record commands).
void replaceDrive(devices::Rig& rig, const std::string& uri) {
    for (qsizetype i = rig.devices.size() - 1; i >= 0; --i) {
        rig.devices[i].roles.removeAll(RigRole::Drive);
        if (rig.devices[i].roles.isEmpty()) rig.devices.removeAt(i);
    }
    rig.devices.push_back({QStringLiteral("drive"), qs(uri), {RigRole::Drive}});
}

/// "sensor", "drive", "tracker": what a device's capabilities make it.
std::vector<std::string> kindsOf(const Device& d) {
    std::vector<std::string> kinds;
    const devices::Capabilities c = d.capabilities();
    if (c & Capability::Wrenches) kinds.emplace_back("sensor");
    if ((c & Capability::ConfigurationSetpoint) || (c & Capability::Configurations))
        kinds.emplace_back("drive");
    if (c & Capability::Markers) kinds.emplace_back("tracker");
    return kinds;
}

std::string join(const std::vector<std::string>& items, const char* separator) {
    std::string out;
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (i) out += separator;
        out += items[i];
    }
    return out;
}

double valueOf(const Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

/// The DOFs a device reports: a drive's mapped ones, else every DOF of `tubes` tubes.
QList<Dof> reportedDofs(const Device* d, int tubes) {
    if (const auto* drive = qobject_cast<const DriveDevice*>(d)) return drive->mappedDofs();
    QList<Dof> all;
    for (int i = 1; i <= tubes; ++i) all << Dof{Dof::Kind::Alpha, i} << Dof{Dof::Kind::Beta, i};
    return all;
}

// ---------------------------------------------------------------------------------------------
// devices

std::string devicesUsage() {
    return "Usage: ctrsense-cli devices [--json]\n"
           "\n"
           "Lists the device plugins found (CTRSENSE_PLUGIN_PATH, then the plugins folder next\n"
           "to the program), one line each: the plugin's id, what its devices are (sensor,\n"
           "drive, tracker: the capabilities of a device made with the default settings, or\n"
           "the plugin metadata's \"kinds\" when a setting has no default), the\n"
           "plugin API version, whether its hardware is present (yes / no / unknown: probe()\n"
           "with the default settings; unknown when it cannot tell without starting, e.g. a\n"
           "network sensor), its URI schemes and name. Plugins that cannot be loaded are\n"
           "warnings on stderr.\n"
           "  --json   one JSON array: [{\"id\", \"name\", \"kind\": [...], \"api_version\",\n"
           "           \"hardware\", \"schemes\": [...], \"file\"}, ...]\n";
}

int runDevicesList(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o =
        toMap(parseOptions(args, {{"--help", false}, {"-h", false}, {"--json", false}}, "devices"));
    if (o.count("--help") || o.count("-h")) {
        out << devicesUsage();
        return kExitOk;
    }
    DeviceRegistry registry;
    scanPlugins(registry, err);
    const bool json = o.count("--json") > 0;
    std::string text = json ? "[" : "";
    bool first = true;
    for (const devices::FactoryInfo& info : registry.factories()) {
        DeviceFactory& f = *info.factory;
        const QJsonObject defaults = f.defaultSettings();
        QJsonObject meta;
        if (info.fileName != QLatin1String("built-in"))
            meta = QPluginLoader(info.fileName)
                       .metaData()
                       .value(QStringLiteral("MetaData"))
                       .toObject();
        std::vector<std::string> kinds;
        try {
            std::unique_ptr<Device> d(f.create(defaults, nullptr));
            if (d) kinds = kindsOf(*d);
        } catch (const std::exception& e) {
            // A device that needs a setting without a default (the Net F/T's address): its
            // plugin's metadata says what its devices are.
            for (const QJsonValue& v : meta.value(QStringLiteral("kinds")).toArray())
                kinds.push_back(ss(v.toString()));
            if (kinds.empty())
                err << "ctrsense-cli: warning: " << ss(info.kind)
                    << ": no device with the default settings: " << e.what() << '\n';
        }
        devices::Presence presence = devices::Presence::Unknown;
        try {
            presence = f.probe(defaults);
        } catch (const std::exception&) {
            // Settings it needs (an address): it cannot tell.
        }
        const int api = meta.value(QStringLiteral("apiVersion")).toInt(devices::kDeviceApiVersion);
        std::vector<std::string> schemes;
        for (const QString& s : f.uriSchemes()) schemes.push_back(ss(s));
        if (json) {
            if (!first) text += ',';
            text += "{\"id\":";
            appendJsonString(text, ss(info.kind));
            text += ",\"name\":";
            appendJsonString(text, ss(info.displayName));
            text += ",\"kind\":[";
            for (std::size_t i = 0; i < kinds.size(); ++i) {
                if (i) text += ',';
                appendJsonString(text, kinds[i]);
            }
            text += "],\"api_version\":" + std::to_string(api) + ",\"hardware\":";
            appendJsonString(text, devices::toString(presence));
            text += ",\"schemes\":[";
            for (std::size_t i = 0; i < schemes.size(); ++i) {
                if (i) text += ',';
                appendJsonString(text, schemes[i]);
            }
            text += "],\"file\":";
            appendJsonString(text, ss(info.fileName));
            text += '}';
        } else {
            char line[512];
            std::snprintf(line, sizeof line, "%-12s %-22s api %d  hardware %-8s %s (%s://)\n",
                          ss(info.kind).c_str(),
                          kinds.empty() ? "unknown" : join(kinds, ",").c_str(), api,
                          devices::toString(presence), ss(info.displayName).c_str(),
                          join(schemes, "://, ").c_str());
            text += line;
        }
        first = false;
    }
    if (json) text += "]\n";
    if (!json && registry.factories().isEmpty())
        text = "no device plugins found (searched: " +
               ss(DeviceRegistry::defaultSearchPaths().join(QStringLiteral(", "))) + ")\n";
    out << text;
    return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// The devices of a rig, made from their URIs, for stream and drive.

struct RunDevice {
    QString name;
    QString uri;
    QList<RigRole> roles;
    std::unique_ptr<Device> device;
    bool started = false;
    // Watching (the command's thread).
    std::int64_t lastPushed = 0;
    std::int64_t lastChangeNs = 0;
};

std::string streamUsage() {
    return "Usage: ctrsense-cli stream (--source URI | --rig FILE) [--drive URI]\n"
           "                          --duration S [--json]\n"
           "\n"
           "Runs the devices (no estimator) for S seconds, then prints per device its state,\n"
           "samples, rate, loss and drops, the last raw wrench sample and the drive's last\n"
           "actual positions.\n"
           "  --source URI   the wrench source (e.g. sim://?rate_hz=1000); it also plays the\n"
           "                 drive and tracker roles when it has those streams (the simulator)\n"
           "  --rig FILE     a rig file (docs/rig-format.md): its robot, devices and limits\n"
           "  --drive URI    the drive, instead of the rig's or the source's\n"
           "  --duration S   seconds to run\n"
           "  --json         one JSON line at the end instead:\n"
           "                 samples      wrench samples received\n"
           "                 rate_hz      their rate over their host times\n"
           "                 lost         gaps in the wrench source's sequence numbers, less\n"
           "                              those it dropped itself\n"
           "                 dropped      samples the devices dropped, queue full (all devices,\n"
           "                              all streams)\n"
           "                 last_wrench  [fx,fy,fz,mx,my,mz] of the last sample, raw, sensor\n"
           "                              frame, N and N·m (null before the first)\n"
           "                 drive_positions  {\"alpha_1\": rad, \"beta_1\": m, ...}: the drive's\n"
           "                              last finite actual positions, its mapped DOFs\n"
           "                 state        {role: state} (stopped, starting, running, silent:\n"
           "                              running but nothing for 0.5 s, reconnecting, error),\n"
           "                              when the time was up; several devices of a role: the\n"
           "                              first\n"
           "                 errors       the devices' messages, \"<device>: <message>\"\n"
           "Exit codes: 0 the stream ran, 1 a device could not be made or started, 2 usage.\n";
}

/// The stream command's run: devices, their queues emptied every 2 ms, what was seen.
class StreamRun {
public:
    std::vector<RunDevice> devices;
    std::vector<std::string> errors;
    int wrenchIndex = -1, driveIndex = -1;

    // Wrench stream.
    std::int64_t samples = 0, gaps = 0, outOfOrder = 0;
    std::int64_t firstHostNs = 0, lastHostNs = 0, lastSequence = 0;
    bool haveWrench = false;
    Wrench lastWrench;
    // Drive.
    std::optional<ConfigurationSample> driveSample;
    std::int64_t driveReports = 0, driveNonFinite = 0;
    // Trackers and other streams.
    std::int64_t markerFrames = 0;

    void drain() {
        for (int i = 0; i < static_cast<int>(devices.size()); ++i) {
            Device* d = devices[static_cast<std::size_t>(i)].device.get();
            if (!d) continue;
            if (i == wrenchIndex) drainWrenches(*d);
            ConfigurationSample c;
            while (d->configurations().tryPop(c)) {
                if (i != driveIndex) continue;
                ++driveReports;
                bool finite = c.q.tubeCount >= 1 && c.q.tubeCount <= kMaxTubes;
                for (const Dof& dof : reportedDofs(d, finite ? c.q.tubeCount : 0))
                    if (dof.tube <= c.q.tubeCount)
                        finite = finite && std::isfinite(valueOf(c.q, dof));
                if (finite)
                    driveSample = c;
                else
                    ++driveNonFinite;
            }
            MarkerFrame f;
            while (d->markers().tryPop(f)) ++markerFrames;
        }
    }

    /// The state text of device i now ("silent" when running with nothing for 0.5 s).
    std::string stateOf(std::size_t i, std::int64_t nowNs) {
        RunDevice& r = devices[i];
        if (!r.device) return "error";
        const DeviceState s = r.device->state();
        if (s == DeviceState::Running && nowNs - r.lastChangeNs > kSilentAfterNs) return "silent";
        return devices::toString(s);
    }

    void watch(std::int64_t nowNs) {
        for (RunDevice& r : devices) {
            if (!r.device) continue;
            const std::int64_t pushed = r.device->pushedSamples();
            if (pushed != r.lastPushed) {
                r.lastPushed = pushed;
                r.lastChangeNs = nowNs;
            }
        }
    }

private:
    void drainWrenches(Device& d) {
        WrenchSample s;
        while (d.wrenches().tryPop(s)) {
            if (haveWrench) {
                if (s.sequence > lastSequence + 1)
                    gaps += s.sequence - lastSequence - 1;
                else if (s.sequence <= lastSequence)
                    ++outOfOrder;
            } else {
                firstHostNs = s.hostNs;
            }
            haveWrench = true;
            lastSequence = s.sequence;
            lastHostNs = s.hostNs;
            lastWrench = s.raw_S;
            ++samples;
        }
    }
};

int runDeviceStream(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--source", true},
                                          {"--rig", true},
                                          {"--drive", true},
                                          {"--duration", true},
                                          {"--json", false}},
                                         "stream"));
    if (o.count("--help") || o.count("-h")) {
        out << streamUsage();
        return kExitOk;
    }
    if (o.count("--source") == o.count("--rig"))
        throw UsageError("stream: give either --source URI or --rig FILE");
    if (!o.count("--duration")) throw UsageError("stream: --duration is required");
    const double duration = parseDuration(o.at("--duration"), "--duration");
    const bool json = o.count("--json") > 0;

    DeviceRegistry registry;
    scanPlugins(registry, err);

    // The rig: a file, or the source (and drive) given on the command line.
    devices::Rig rig;
    std::optional<Robot> robot;
    if (o.count("--rig")) {
        const QString file = qs(o.at("--rig"));
        rig = devices::loadRigFile(file);
        if (!rig.robot.isEmpty())
            robot = devices::applyRigCalibration(loadRobotFile(ss(rig.robotPath(file))), rig);
    } else {
        rig.name = QStringLiteral("command line");
        rig.devices.push_back({QStringLiteral("source"), qs(o.at("--source")), {RigRole::Wrench}});
    }
    if (o.count("--drive")) replaceDrive(rig, o.at("--drive"));

    StreamRun run;
    int failed = 0;
    for (const devices::RigDevice& d : rig.devices) {
        RunDevice r;
        r.name = d.name;
        r.uri = d.uri;
        r.roles = d.roles;
        try {
            r.device = devices::makeRigDevice(devices::parseDeviceUri(d.uri, registry),
                                             robot ? &*robot : nullptr, rig.driveLimits);
        } catch (const std::exception& e) {
            run.errors.push_back(ss(d.name) + ": " + e.what());
            ++failed;
            r.device.reset();
        }
        run.devices.push_back(std::move(r));
    }
    // --source: the source plays the roles its streams allow (the simulator all three).
    if (o.count("--source") && run.devices.front().device) {
        RunDevice& s = run.devices.front();
        const devices::Capabilities c = s.device->capabilities();
        if ((c & Capability::Configurations) && !o.count("--drive")) s.roles << RigRole::Drive;
        if (c & Capability::Markers) s.roles << RigRole::Tracker;
    }
    for (std::size_t i = 0; i < run.devices.size(); ++i) {
        const RunDevice& r = run.devices[i];
        if (r.roles.contains(RigRole::Wrench) && run.wrenchIndex < 0)
            run.wrenchIndex = static_cast<int>(i);
        if (r.roles.contains(RigRole::Drive) && run.driveIndex < 0)
            run.driveIndex = static_cast<int>(i);
    }

    // Messages from the devices' threads arrive queued, in this thread's event loop.
    QObject context;
    for (RunDevice& r : run.devices) {
        if (!r.device) continue;
        const std::string name = ss(r.name);
        QObject::connect(
            r.device.get(), &Device::errorOccurred, &context,
            [&run, name](const QString& m) { run.errors.push_back(name + ": " + ss(m)); });
    }
    const std::int64_t startNs = steadyNowNs();
    for (RunDevice& r : run.devices) {
        if (!r.device) continue;
        r.lastChangeNs = startNs;
        r.started = r.device->start();
        if (!r.started) ++failed;  // errorOccurred carries the reason
        r.lastPushed = r.device->pushedSamples();
    }

    QEventLoop loop;
    QTimer drain;
    drain.setTimerType(Qt::PreciseTimer);
    QObject::connect(&drain, &QTimer::timeout, &context, [&run] {
        run.drain();
        run.watch(steadyNowNs());
    });
    drain.start(kDrainIntervalMs);
    QTimer::singleShot(static_cast<int>(std::ceil(duration * 1000.0)), &loop, &QEventLoop::quit);
    QElapsedTimer elapsed;
    elapsed.start();
    loop.exec();
    drain.stop();
    const double ranS = static_cast<double>(elapsed.nsecsElapsed()) * 1e-9;

    // The states when the time was up, then everything stopped and the rest drained.
    run.drain();
    const std::int64_t endNs = steadyNowNs();
    run.watch(endNs);
    std::vector<std::pair<std::string, std::string>> states;  // role, state
    std::vector<std::string> deviceStates(run.devices.size());
    for (std::size_t i = 0; i < run.devices.size(); ++i) {
        deviceStates[i] = run.stateOf(i, endNs);
        for (const RigRole role : run.devices[i].roles) {
            const std::string key = devices::toString(role);
            if (std::none_of(states.begin(), states.end(),
                             [&](const auto& s) { return s.first == key; }))
                states.emplace_back(key, deviceStates[i]);
        }
    }
    for (RunDevice& r : run.devices)
        if (r.device) r.device->stop();
    QCoreApplication::processEvents();  // messages still queued
    run.drain();

    std::int64_t dropped = 0, wrenchDrops = 0;
    for (std::size_t i = 0; i < run.devices.size(); ++i) {
        const Device* d = run.devices[i].device.get();
        if (!d) continue;
        dropped += d->droppedSamples();
        if (static_cast<int>(i) == run.wrenchIndex) wrenchDrops = d->drops().wrenches;
    }
    const std::int64_t lost = std::max<std::int64_t>(0, run.gaps - wrenchDrops);
    const double rateHz = run.samples >= 2 && run.lastHostNs > run.firstHostNs
                              ? static_cast<double>(run.samples - 1) * 1e9 /
                                    static_cast<double>(run.lastHostNs - run.firstHostNs)
                              : 0.0;
    const Device* drive = run.driveIndex >= 0
                              ? run.devices[static_cast<std::size_t>(run.driveIndex)].device.get()
                              : nullptr;
    if (!run.driveSample && drive)
        if (const auto* dd = qobject_cast<const DriveDevice*>(drive))
            run.driveSample = dd->actualConfiguration();
    std::vector<std::pair<std::string, double>> positions;
    if (run.driveSample) {
        const Configuration& q = run.driveSample->q;
        for (const Dof& dof : reportedDofs(drive, q.tubeCount))
            if (dof.tube <= q.tubeCount) positions.emplace_back(dof.name(), valueOf(q, dof));
    }

    for (const std::string& e : run.errors) err << "ctrsense-cli: " << e << '\n';
    std::string text;
    if (json) {
        text += "{\"samples\":" + std::to_string(run.samples) + ",\"rate_hz\":";
        appendJsonNumber(text, rateHz);
        text += ",\"lost\":" + std::to_string(lost) + ",\"dropped\":" + std::to_string(dropped);
        text += ",\"last_wrench\":";
        if (run.haveWrench) {
            const Wrench& w = run.lastWrench;
            text += '[';
            for (int k = 0; k < 6; ++k) {
                if (k) text += ',';
                appendJsonNumber(text, k < 3 ? w.force[k] : w.moment[k - 3]);
            }
            text += ']';
        } else {
            text += "null";
        }
        text += ",\"drive_positions\":{";
        for (std::size_t i = 0; i < positions.size(); ++i) {
            if (i) text += ',';
            appendJsonString(text, positions[i].first);
            text += ':';
            appendJsonNumber(text, positions[i].second);
        }
        text += "},\"state\":{";
        for (std::size_t i = 0; i < states.size(); ++i) {
            if (i) text += ',';
            appendJsonString(text, states[i].first);
            text += ':';
            appendJsonString(text, states[i].second);
        }
        text += "},\"errors\":[";
        for (std::size_t i = 0; i < run.errors.size(); ++i) {
            if (i) text += ',';
            appendJsonString(text, run.errors[i]);
        }
        text += "]}\n";
    } else {
        char line[512];
        for (std::size_t i = 0; i < run.devices.size(); ++i) {
            const RunDevice& r = run.devices[i];
            std::vector<std::string> roles;
            for (const RigRole role : r.roles) roles.emplace_back(devices::toString(role));
            text +=
                ss(r.name) + " (" + join(roles, ", ") + "; " + ss(r.uri) + "): " + deviceStates[i];
            if (r.device) {
                std::snprintf(line, sizeof line, ", %lld samples pushed, %lld dropped",
                              static_cast<long long>(r.device->pushedSamples()),
                              static_cast<long long>(r.device->droppedSamples()));
                text += line;
            }
            text += '\n';
        }
        std::snprintf(line, sizeof line,
                      "wrench: %lld samples in %.3f s, %.1f Hz, %lld lost, %lld out of order\n",
                      static_cast<long long>(run.samples), ranS, rateHz,
                      static_cast<long long>(lost), static_cast<long long>(run.outOfOrder));
        text += line;
        if (run.haveWrench) {
            const Wrench& w = run.lastWrench;
            std::snprintf(line, sizeof line,
                          "last wrench (raw, sensor frame): f = %.6g, %.6g, %.6g N; m = %.6g, "
                          "%.6g, %.6g N·m\n",
                          w.force.x(), w.force.y(), w.force.z(), w.moment.x(), w.moment.y(),
                          w.moment.z());
            text += line;
        }
        if (drive) {
            std::snprintf(line, sizeof line, "drive: %lld reports (%lld not finite)",
                          static_cast<long long>(run.driveReports),
                          static_cast<long long>(run.driveNonFinite));
            text += line;
            if (const auto* dd = qobject_cast<const DriveDevice*>(drive))
                text += std::string(", ") + devices::toString(dd->motionState());
            for (const auto& [name, v] : positions)
                text += "; " + name + " = " + formatShort(v) +
                        (name.rfind("alpha", 0) == 0 ? " rad" : " m");
            text += '\n';
        }
        if (run.markerFrames > 0 ||
            std::any_of(run.devices.begin(), run.devices.end(),
                        [](const RunDevice& r) { return r.roles.contains(RigRole::Tracker); })) {
            text += "markers: " + std::to_string(run.markerFrames) + " frames\n";
        }
        text += "errors: " + std::to_string(run.errors.size()) + '\n';
    }
    out << text;
    return failed > 0 ? kExitRuntime : kExitOk;
}

// ---------------------------------------------------------------------------------------------
// record

std::string recordUsage() {
    return "Usage: ctrsense-cli record (--source URI | --rig FILE) [--drive URI] [--robot FILE]\n"
           "                          --duration S --out DIR [--estimates] [--notes TEXT]\n"
           "\n"
           "Records a session (docs/session-format.md) while estimating every sample: runs the\n"
           "devices and the estimator for S seconds and writes DIR/session.json first, then\n"
           "the streams wrench.csv, config.csv, markers.csv, events.csv (and estimates.csv),\n"
           "flushed every 100 ms and synced to disk every second.\n"
           "  --source URI   the wrench source (e.g. sim://?rate_hz=8000); it also plays the\n"
           "                 drive and tracker roles when it has those streams (the simulator)\n"
           "  --rig FILE     a rig file (docs/rig-format.md): its robot, devices and limits\n"
           "  --drive URI    the drive, instead of the rig's or the source's\n"
           "  --robot FILE   the robot (default: the rig's, else the bundled paper robot)\n"
           "  --duration S   seconds to record\n"
           "  --out DIR      the session folder: it must not exist, or be empty\n"
           "  --estimates    also record the tip of every estimate (estimates.csv)\n"
           "  --notes TEXT   free text for session.json\n"
           "Prints one JSON line at the end: {\"dir\", \"seconds\", \"rows\": {\"wrench\",\n"
           "\"config\", \"markers\", \"estimates\", \"events\"}, \"bytes\", \"lost\" (records the\n"
           "recorder could not take: 0), \"estimated\", \"skipped\" (samples the estimator\n"
           "skipped to stay live; the recording keeps them all), \"errors\"}.\n"
           "Exit codes: 0 recorded, 1 a device, the folder or the disk failed (what was\n"
           "written is kept), 2 usage.\n";
}

/// The paper's two-tube robot, compiled into the tool (resources/ctrsense.qrc).
Robot bundledRobot() {
    QFile f(QStringLiteral(":/robots/robot-paper-two-tube.json"));
    if (!f.open(QIODevice::ReadOnly)) throw std::runtime_error("the bundled robot is missing");
    return parseRobotJson(f.readAll().toStdString(), "bundled robot-paper-two-tube.json");
}

/// Refused before any device starts: a session is never recorded over another.
void refuseUsedFolder(const std::string& dir) {
    std::error_code ec;
    if (std::filesystem::exists(dir, ec) &&
        (!std::filesystem::is_directory(dir, ec) || !std::filesystem::is_empty(dir, ec)))
        throw std::runtime_error(dir + ": exists and is not an empty folder (a session is "
                                       "never recorded over another)");
}

/// A rig running with the estimator, as record and sweep run it: the devices of --rig (or one
/// --source in every role), --drive in place of the rig's drive, --robot (default: the rig's,
/// else the bundled paper robot). Messages of the rig and the estimator collect in `errors`.
struct LiveRig {
    DeviceRegistry registry;
    devices::Rig rig;
    std::optional<Robot> robot;
    std::unique_ptr<pipeline::RigRunner> runner;
    std::unique_ptr<pipeline::EstimatorWorker> worker;
    std::vector<std::string> errors;
    QObject context;
};

/// Makes and starts the devices and the worker. Throws std::runtime_error naming the device
/// that cannot be made or started.
void openLiveRig(LiveRig& live, const Options& o, const char* command, std::ostream& err) {
    scanPlugins(live.registry, err);
    if (o.count("--robot")) live.robot = loadRobotFile(o.at("--robot"));
    if (o.count("--rig")) {
        const QString file = qs(o.at("--rig"));
        live.rig = devices::loadRigFile(file);
        if (!live.robot && !live.rig.robot.isEmpty())
            live.robot = devices::applyRigCalibration(loadRobotFile(ss(live.rig.robotPath(file))), live.rig);
    } else {
        live.rig.name = QStringLiteral("command line");
        QList<RigRole> roles{RigRole::Wrench, RigRole::Tracker};
        if (!o.count("--drive")) roles << RigRole::Drive;
        live.rig.devices.push_back({QStringLiteral("source"), qs(o.at("--source")), roles});
    }
    if (o.count("--drive")) replaceDrive(live.rig, o.at("--drive"));
    if (!live.robot) live.robot = bundledRobot();

    live.runner = std::make_unique<pipeline::RigRunner>(live.registry, live.rig, *live.robot);
    pipeline::RigRunner& runner = *live.runner;
    std::vector<std::string>& errors = live.errors;
    QObject::connect(&runner, &pipeline::RigRunner::message, &live.context,
                     [&errors](const QString& m) { errors.push_back(ss(m)); });
    for (int i = 0; i < runner.count(); ++i)
        if (!runner.status(i).made)
            throw std::runtime_error(ss(runner.status(i).name) + ": " + ss(runner.status(i).lastError));
    live.worker = std::make_unique<pipeline::EstimatorWorker>(*live.robot, pipeline::WorkerSettings{});
    pipeline::EstimatorWorker& worker = *live.worker;
    QObject::connect(&worker, &pipeline::EstimatorWorker::errorOccurred, &live.context,
                     [&errors](const QString& m) { errors.push_back("estimator: " + ss(m)); });
    if (!runner.attachTo(worker))
        throw std::runtime_error(std::string(command) + ": no device holds the wrench role");
    runner.startAll();
    for (int i = 0; i < runner.count(); ++i)
        if (runner.device(i) && runner.device(i)->state() == DeviceState::Error)
            throw std::runtime_error(ss(runner.status(i).name) + ": " +
                                     ss(runner.device(i)->lastError()));
    if (!worker.start()) throw std::runtime_error(std::string(command) + ": the estimator did not start");
}

/// session.json's description of a live rig (pipeline::describeRun, the GUI's too).
session::SessionInfo describeLiveRig(const LiveRig& live, const std::string& notes) {
    session::SessionInfo info =
        pipeline::describeRun(*live.worker, live.runner.get(), ss(live.rig.name), CTRSENSE_VERSION, notes);
    info.robot = *live.robot;
    return info;
}

int runRecordCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--source", true},
                                          {"--rig", true},
                                          {"--drive", true},
                                          {"--robot", true},
                                          {"--duration", true},
                                          {"--out", true},
                                          {"--estimates", false},
                                          {"--notes", true}},
                                         "record"));
    if (o.count("--help") || o.count("-h")) {
        out << recordUsage();
        return kExitOk;
    }
    if (o.count("--source") == o.count("--rig"))
        throw UsageError("record: give either --source URI or --rig FILE");
    if (!o.count("--duration")) throw UsageError("record: --duration is required");
    if (!o.count("--out")) throw UsageError("record: --out DIR is required");
    const double duration = parseDuration(o.at("--duration"), "--duration");
    const std::string dir = o.at("--out");
    refuseUsedFolder(dir);

    LiveRig live;
    openLiveRig(live, o, "record", err);
    pipeline::RigRunner& runner = *live.runner;
    pipeline::EstimatorWorker& worker = *live.worker;
    std::vector<std::string>& errors = live.errors;
    QObject& context = live.context;
    const Robot* robot = &*live.robot;
    const session::SessionInfo info = describeLiveRig(live, o.count("--notes") ? o.at("--notes") : std::string());
    pipeline::SessionRecorder recorder(worker);
    pipeline::SessionRecorder::Options ro;
    ro.estimates = o.count("--estimates") > 0;
    ro.drive = qobject_cast<DriveDevice*>(runner.deviceWithRole(RigRole::Drive));
    worker.output().update();
    ro.initialConfiguration = worker.output().front().sequence >= 0 ? worker.output().front().q
                                                                     : Configuration::home(robot->tubeCount());
    QString why;
    if (!recorder.start(qs(dir), info, ro, &why)) throw std::runtime_error(ss(why));
    QObject::connect(&runner, &pipeline::RigRunner::message, &context, [&recorder](const QString& m) {
        recorder.addEvent(QStringLiteral("state"), QStringLiteral("rig"), m);
    });
    bool diskFailed = false;
    QEventLoop loop;
    QObject::connect(&recorder, &pipeline::SessionRecorder::failed, &context,
                     [&](const QString& m) {
                         errors.push_back("recording: " + ss(m));
                         diskFailed = true;
                         loop.quit();
                     });
    QTimer poll;
    QObject::connect(&poll, &QTimer::timeout, &context, [&runner] { runner.poll(steadyNowNs()); });
    poll.start(100);
    QTimer::singleShot(static_cast<int>(std::ceil(duration * 1000.0)), &loop, &QEventLoop::quit);
    loop.exec();
    poll.stop();
    const pipeline::SessionRecorder::Status st = recorder.stop();
    worker.output().update();
    const Snapshot& snap = worker.output().front();
    const std::int64_t estimated = snap.estimates, skipped = snap.skipped;
    worker.stop();
    runner.stopAll();
    QCoreApplication::processEvents();  // messages still queued

    for (const std::string& e : errors) err << "ctrsense-cli: " << e << '\n';
    std::string text = "{\"dir\":";
    appendJsonString(text, dir);
    text += ",\"seconds\":";
    appendJsonNumber(text, st.elapsedS);
    text += ",\"rows\":{\"wrench\":" + std::to_string(st.wrenchRows) +
            ",\"config\":" + std::to_string(st.configRows) +
            ",\"markers\":" + std::to_string(st.markerRows) +
            ",\"estimates\":" + std::to_string(st.estimateRows) +
            ",\"events\":" + std::to_string(st.eventRows) + "},\"bytes\":" + std::to_string(st.bytes) +
            ",\"lost\":" + std::to_string(st.lost) + ",\"estimated\":" + std::to_string(estimated) +
            ",\"skipped\":" + std::to_string(skipped) + ",\"errors\":[";
    for (std::size_t i = 0; i < errors.size(); ++i) {
        if (i) text += ',';
        appendJsonString(text, errors[i]);
    }
    text += "]}\n";
    out << text;
    return st.failed || diskFailed ? kExitRuntime : kExitOk;
}

// ---------------------------------------------------------------------------------------------
// sweep

std::string sweepUsage() {
    return "Usage: ctrsense-cli sweep --rig FILE --plan PLAN.json --out DIR [--drive URI]\n"
           "                         [--robot FILE] [--estimates] [--notes TEXT]\n"
           "\n"
           "The paper's experiment on the real rig (docs/sweep.md): the drive visits every\n"
           "configuration of the plan in order; at each it waits until the drive reports the\n"
           "move done, settles for settle_s, averages the base wrench (calibrated and tared,\n"
           "as the estimator takes it) over average_s and records the hold. The whole run is\n"
           "one session in DIR (docs/session-format.md) plus DIR/holds.csv, one row per hold:\n"
           "t_start,t_end, the drive's configuration, the target (cmd_), fx..mz, std_fx..std_mz,\n"
           "samples, refused, skipped, hold, entry, pass. Every target is checked against the\n"
           "drive's limits and the robot's rules before the first move. A simulated sensor of\n"
           "the rig is given each configuration the drive reaches.\n"
           "  --rig FILE     the rig (docs/rig-format.md): its robot, devices and drive limits\n"
           "  --plan FILE    the plan (resources/plans/paper-sweep.json: the paper's sweep)\n"
           "  --out DIR      the session folder: it must not exist, or be empty\n"
           "  --drive URI    the drive, instead of the rig's\n"
           "  --robot FILE   the robot (default: the rig's)\n"
           "  --estimates    also record the tip of every estimate (estimates.csv)\n"
           "  --notes TEXT   free text for session.json\n"
           "  --dry-run      only check the plan against the rig (nothing moves, no folder):\n"
           "                 {\"holds\", \"estimated_s\", \"valid\", \"reason\"}\n"
           "Progress lines go to stderr; at the end one JSON line: {\"dir\", \"holds\" (done),\n"
           "\"of\" (planned), \"seconds\", \"aborted\", \"reason\" (null unless aborted), \"rows\":\n"
           "{\"wrench\", \"config\", \"events\"}, \"errors\"}.\n"
           "Exit codes: 0 every hold recorded, 1 refused or aborted (the reason on stderr; what\n"
           "was recorded is kept), 2 usage.\n";
}

int runSweepCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--rig", true},
                                          {"--plan", true},
                                          {"--out", true},
                                          {"--drive", true},
                                          {"--robot", true},
                                          {"--estimates", false},
                                          {"--notes", true},
                                          {"--dry-run", false}},
                                         "sweep"));
    if (o.count("--help") || o.count("-h")) {
        out << sweepUsage();
        return kExitOk;
    }
    if (!o.count("--rig")) throw UsageError("sweep: --rig FILE is required");
    if (!o.count("--plan")) throw UsageError("sweep: --plan FILE is required");
    if (!o.count("--out")) throw UsageError("sweep: --out DIR is required");
    const std::string dir = o.at("--out");
    // The plan and the folder first: nothing starts for a plan that cannot be read.
    SweepPlan plan = loadSweepPlanFile(o.at("--plan"));
    if (!o.count("--dry-run")) refuseUsedFolder(dir);

    LiveRig live;
    openLiveRig(live, o, "sweep", err);
    pipeline::RigRunner& runner = *live.runner;
    auto* drive = qobject_cast<DriveDevice*>(runner.deviceWithRole(RigRole::Drive));
    if (!drive) throw std::runtime_error("sweep: the rig has no drive (a device with the drive role)");
    // The drive's start is asynchronous: wait until it runs (or fails).
    QElapsedTimer waited;
    waited.start();
    while (drive->state() == DeviceState::Starting && waited.elapsed() < 10000)
        QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    if (drive->state() != DeviceState::Running)
        throw std::runtime_error("sweep: the drive is " + std::string(devices::toString(drive->state())) +
                                 (drive->lastError().isEmpty() ? "" : ": " + ss(drive->lastError())));

    pipeline::SweepRunner::Setup setup;
    setup.worker = live.worker.get();
    setup.drive = drive;
    setup.follower = pipeline::sweepFollower(runner);
    setup.robot = *live.robot;
    setup.dir = qs(dir);
    setup.info = describeLiveRig(live, o.count("--notes") ? o.at("--notes") : std::string());
    setup.estimates = o.count("--estimates") > 0;
    const int total = static_cast<int>(plan.holdCount());
    const double estimate = pipeline::estimateSweepSeconds(plan, live.rig.driveLimits,
                                                           drive->commandedConfiguration());
    if (o.count("--dry-run")) {
        const QString why = pipeline::SweepRunner::checkPlan(plan, *drive, *live.robot);
        live.worker->stop();
        runner.stopAll();
        std::string text = "{\"holds\":" + std::to_string(total) + ",\"estimated_s\":";
        appendJsonNumber(text, estimate);
        text += std::string(",\"valid\":") + (why.isEmpty() ? "true" : "false") + ",\"reason\":";
        if (why.isEmpty())
            text += "null";
        else
            appendJsonString(text, ss(why));
        out << text << "}\n";
        if (!why.isEmpty()) err << "ctrsense-cli: sweep: plan refused: " << ss(why) << '\n';
        return why.isEmpty() ? kExitOk : kExitRuntime;
    }
    pipeline::SweepRunner sweep(std::move(plan), setup);
    QEventLoop loop;
    QObject::connect(&sweep, &pipeline::SweepRunner::message, &live.context,
                     [&err](const QString& m) { err << "ctrsense-cli: sweep: " << ss(m) << '\n'; });
    QObject::connect(&sweep, &pipeline::SweepRunner::progress, &live.context,
                     [&err, &sweep](int done, int of) {
                         char line[128];
                         std::snprintf(line, sizeof line, "ctrsense-cli: sweep: %d/%d holds, %.1f s\n", done,
                                       of, sweep.elapsedS());
                         err << line;
                     });
    QObject::connect(&sweep, &pipeline::SweepRunner::finished, &loop, &QEventLoop::quit);
    QObject::connect(&runner, &pipeline::RigRunner::message, &live.context, [&sweep](const QString& m) {
        if (sweep.recorder()) sweep.recorder()->addEvent(QStringLiteral("state"), QStringLiteral("rig"), m);
    });
    QTimer poll;
    QObject::connect(&poll, &QTimer::timeout, &live.context, [&runner] { runner.poll(steadyNowNs()); });
    poll.start(100);
    {
        char line[160];
        std::snprintf(line, sizeof line,
                      "ctrsense-cli: sweep: %d holds, about %.0f s at the rig's speed limits\n", total,
                      estimate);
        err << line;
    }
    QString why;
    if (!sweep.start(&why)) throw std::runtime_error("sweep: " + ss(why));
    loop.exec();
    poll.stop();
    live.worker->stop();
    runner.stopAll();
    QCoreApplication::processEvents();

    const pipeline::SessionRecorder::Status& st = sweep.recordStatus();
    const bool aborted = sweep.state() == pipeline::SweepRunner::State::Aborted;
    for (const std::string& e : live.errors) err << "ctrsense-cli: " << e << '\n';
    std::string text = "{\"dir\":";
    appendJsonString(text, dir);
    text += ",\"holds\":" + std::to_string(sweep.holdsDone()) + ",\"of\":" + std::to_string(total) +
            ",\"seconds\":";
    appendJsonNumber(text, sweep.elapsedS());
    text += std::string(",\"aborted\":") + (aborted ? "true" : "false") + ",\"reason\":";
    if (aborted)
        appendJsonString(text, ss(sweep.reason()));
    else
        text += "null";
    text += ",\"rows\":{\"wrench\":" + std::to_string(st.wrenchRows) + ",\"config\":" +
            std::to_string(st.configRows) + ",\"events\":" + std::to_string(st.eventRows) +
            "},\"errors\":[";
    for (std::size_t i = 0; i < live.errors.size(); ++i) {
        if (i) text += ',';
        appendJsonString(text, live.errors[i]);
    }
    text += "]}\n";
    out << text;
    if (aborted) {
        err << "ctrsense-cli: sweep aborted: " << ss(sweep.reason()) << '\n';
        return kExitRuntime;
    }
    return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// drive

std::string driveUsage() {
    return "Usage: ctrsense-cli drive --drive URI [--robot FILE]\n"
           "                         (--home | --move LIST | --jog DOF,DELTA) [--timeout S]\n"
           "\n"
           "Moves a drive once, waits until it reports the move reached, then prints the\n"
           "actual configuration (the configuration CSV's header and one row, SI).\n"
           "  --drive URI      the drive (e.g. fakedrive://?rate_hz=100)\n"
           "  --robot FILE     the robot whose validity rules every set-point keeps; without\n"
           "                   it only the rules that need no tube lengths are checked\n"
           "  --home           run the homing cycle (to alpha = 0, beta = 0)\n"
           "  --move LIST      alpha_i,beta_i per tube, innermost first, as --config takes it\n"
           "                   ('deg', 'mm' accepted); values of DOFs the drive does not map\n"
           "                   are ignored (a warning names them)\n"
           "  --jog DOF,DELTA  move one DOF by DELTA from its commanded value, e.g.\n"
           "                   alpha_1,10deg or beta_2,-2mm\n"
           "  --timeout S      seconds to wait (default 60); then the motion is stopped\n"
           "Exit codes: 0 reached, 1 refused (the reason names the rule), alarm, cancelled,\n"
           "timeout or a drive that does not start, 2 usage.\n";
}

int runDriveCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--drive", true},
                                          {"--robot", true},
                                          {"--home", false},
                                          {"--move", true},
                                          {"--jog", true},
                                          {"--timeout", true}},
                                         "drive"));
    if (o.count("--help") || o.count("-h")) {
        out << driveUsage();
        return kExitOk;
    }
    if (!o.count("--drive")) throw UsageError("drive: --drive is required");
    if (o.count("--home") + o.count("--move") + o.count("--jog") != 1)
        throw UsageError("drive: give one of --home, --move LIST or --jog DOF,DELTA");
    const double timeout = o.count("--timeout") ? parseDuration(o.at("--timeout"), "--timeout")
                                                : kDefaultDriveTimeoutSeconds;
    // The jog's syntax before any plugin or file is touched.
    std::optional<Dof> jogDof;
    std::string jogDelta;
    if (o.count("--jog")) {
        const auto items = splitList(o.at("--jog"));
        if (items.size() != 2)
            throw UsageError("--jog: expected DOF,DELTA (e.g. alpha_1,10deg), got " +
                             quoteExcerpt(o.at("--jog")));
        jogDof = devices::parseDof(items[0]);
        if (!jogDof)
            throw UsageError("--jog: " + quoteExcerpt(items[0]) +
                             " is not a DOF (alpha_<i> or beta_<i>)");
        jogDelta = std::string(items[1]);
    }
    std::optional<Robot> robot;
    if (o.count("--robot")) robot = loadRobotFile(o.at("--robot"));

    DeviceRegistry registry;
    scanPlugins(registry, err);
    const QString uri = qs(o.at("--drive"));
    devices::ResolvedDeviceUri resolved;
    try {
        resolved = devices::parseDeviceUri(uri, registry);
    } catch (const devices::DeviceUriError& e) {
        throw UsageError(std::string("--drive: ") + e.what());
    }
    RunDevice r;
    r.name = QStringLiteral("drive");
    r.device = devices::makeRigDevice(resolved, robot ? &*robot : nullptr, {});
    auto* drive = qobject_cast<DriveDevice*>(r.device.get());
    if (!drive)
        throw UsageError("--drive: " + quoteExcerpt(ss(uri)) + " is a " + ss(r.device->kind()) +
                         " device, not a drive");
    if (!robot)
        err << "ctrsense-cli: warning: no --robot: only the rules that need no tube lengths are "
               "checked (beta <= 0, beta_i <= beta_i+1)\n";

    // Parsed for the drive's tubes; the values of DOFs it does not map are named.
    Configuration move;
    double delta = 0;
    if (o.count("--move")) {
        try {
            move = parseConfiguration(o.at("--move"), drive->tubeCount());
        } catch (const UsageError& e) {
            std::string m = e.what();
            if (m.rfind("--config", 0) == 0) m.replace(0, 8, "--move");
            throw UsageError(m);
        }
        const Configuration kept = drive->commandedConfiguration();
        const QList<Dof> mapped = drive->mappedDofs();
        std::vector<std::string> ignored;
        for (int i = 1; i <= move.tubeCount; ++i) {
            for (const Dof dof : {Dof{Dof::Kind::Alpha, i}, Dof{Dof::Kind::Beta, i}}) {
                if (!mapped.contains(dof) && valueOf(move, dof) != valueOf(kept, dof))
                    ignored.push_back(dof.name());
            }
        }
        if (!ignored.empty())
            err << "ctrsense-cli: warning: " << join(ignored, ", ")
                << (ignored.size() == 1 ? " is" : " are") << " not mapped by the drive ("
                << ss(drive->kind()) << "): the value" << (ignored.size() == 1 ? " is" : "s are")
                << " ignored\n";
    }
    if (jogDof) {
        delta = parseQuantity(jogDelta, jogDof->isRotation() ? Quantity::Angle : Quantity::Length,
                              "--jog: " + jogDof->name());
    }

    if (!drive->start())
        throw std::runtime_error("the drive does not start: " + ss(drive->lastError()));

    // One command: every rejection is this one's; reached and cancelled name their id.
    QEventLoop loop;
    QObject context;
    std::optional<std::string> failure;
    bool done = false;
    SetpointId id = 0;
    const auto finish = [&](std::optional<std::string> why) {
        if (done) return;
        done = true;
        failure = std::move(why);
        loop.quit();
    };
    QObject::connect(drive, &DriveDevice::setpointRejected, &context,
                     [&](SetpointId, const QString& why) {
                         finish("the drive refused the set-point: " + ss(why));
                     });
    QObject::connect(drive, &DriveDevice::setpointReached, &context, [&](SetpointId reached) {
        if (reached == id) finish(std::nullopt);
    });
    QObject::connect(drive, &DriveDevice::setpointCancelled, &context,
                     [&](SetpointId c, const QString& why) {
                         if (c != id) return;
                         const QString e = drive->lastError();
                         if (drive->motionState() == MotionState::Alarm && !e.isEmpty())
                             finish("the drive is in alarm: " + ss(e));
                         else
                             finish("the set-point was cancelled: " + ss(why));
                     });
    QObject::connect(drive, &DriveDevice::motionStateChanged, &context, [&](MotionState s) {
        if (s == MotionState::Alarm) {
            const QString e = drive->lastError();
            finish("the drive is in alarm" + (e.isEmpty() ? std::string() : ": " + ss(e)));
        }
    });
    if (o.count("--home"))
        id = drive->home();
    else if (jogDof)
        id = drive->jog(*jogDof, delta);
    else
        id = drive->moveTo(move);
    // A set-point reached at once, or an alarm the drive started in.
    if (!done && drive->motionState() == MotionState::Alarm && drive->activeSetpoint() != id)
        finish("the drive is in alarm: " + ss(drive->lastError()));
    QTimer::singleShot(static_cast<int>(std::ceil(timeout * 1000.0)), &context, [&] {
        finish("timeout: the drive did not report the move reached within " + formatShort(timeout) +
               " s (it is " + devices::toString(drive->motionState()) +
               "); the motion was stopped");
        drive->stopMotion();
    });
    if (!done) loop.exec();

    const std::optional<ConfigurationSample> actual = drive->actualConfiguration();
    drive->stop();
    if (failure) throw std::runtime_error(*failure);
    if (!actual) throw std::runtime_error("the drive reported no configuration");
    std::string header, row;
    for (int i = 0; i < actual->q.tubeCount; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const std::string n = std::to_string(i + 1);
        header += (i ? ",alpha_" : "alpha_") + n + ",beta_" + n;
        if (i) row += ',';
        appendNumber(row, actual->q.alpha[k]);
        row += ',';
        appendNumber(row, actual->q.beta[k]);
    }
    out << header << '\n' << row << '\n';
    return kExitOk;
}

}  // namespace

int runDevices(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runDevicesList(args, out, err);
}

int runStreamDevices(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runDeviceStream(args, out, err);
}

int runDrive(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runDriveCommand(args, out, err);
}

int runRecord(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runRecordCommand(args, out, err);
}

int runSweep(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runSweepCommand(args, out, err);
}

}  // namespace ctr::cli
