#include "ctr/session.h"
#include "ctr/tare_rule.h"

#include <algorithm>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <system_error>

#include "ctr/detail/strict_json.h"
#include "ctr/estimator.h"
#include "ctr/file_input.h"
#include "ctr/markers.h"
#include "ctr/status.h"
#include "ctr/text.h"

namespace ctr::session {

namespace fs = std::filesystem;
using detail::Json;
using detail::JsonFieldError;
using detail::JsonReader;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string errnoText(int error) { return std::generic_category().message(error); }

std::string join(const std::string& dir, const char* name) { return (fs::path(dir) / name).string(); }

Json matrixJson(const Mat3& R) {
    Json m = Json::array();
    for (int r = 0; r < 3; ++r) m.push_back({R(r, 0), R(r, 1), R(r, 2)});
    return m;
}

bool boolean(const JsonReader& in, const Json& v, const std::string& field) {
    if (!v.is_boolean()) in.fail(field, "true or false expected");
    return v.get<bool>();
}

int integer(const JsonReader& in, const Json& v, const std::string& field, int lo, int hi) {
    const double x = in.number(v, field);
    if (x != std::floor(x) || x < lo || x > hi)
        in.fail(field, "an integer from " + std::to_string(lo) + " to " + std::to_string(hi) +
                           " expected");
    return static_cast<int>(x);
}

void fsyncDir(const std::string& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        ::fsync(fd);
        ::close(fd);
    }
}

/// A CSV cell holding text: quoted when it has a comma, a quote or a line end.
void appendText(std::string& out, const std::string& text) {
    if (text.find_first_of(",\"\r\n") == std::string::npos) {
        out += text;
        return;
    }
    out += '"';
    for (char c : text) {
        if (c == '"') out += '"';
        out += (c == '\n' || c == '\r') ? ' ' : c;
    }
    out += '"';
}

/// One events.csv row (with its line end): t, the quoted texts, the values or empty cells.
void appendEventRow(std::string& out, double t, const std::string& kind, const std::string& source,
                    const std::string& message, const Wrench* values) {
    char buf[32];
    auto real = [&](double v) {
        if (!std::isfinite(v)) return;
        const auto r = std::to_chars(buf, buf + sizeof buf, v);
        out.append(buf, static_cast<std::size_t>(r.ptr - buf));
    };
    real(t);
    for (const std::string* text : {&kind, &source, &message}) {
        out += ',';
        appendText(out, *text);
    }
    for (int k = 0; k < 6; ++k) {
        out += ',';
        if (values) real(k < 3 ? values->force[k] : values->moment[k - 3]);
    }
    out += '\n';
}

/// Splits one CSV line with quoted cells ("" inside quotes is a quote).
std::vector<std::string> splitQuoted(std::string_view line) {
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
                cells.back() += '"';
                ++i;
            } else if (c == '"') {
                quoted = false;
            } else {
                cells.back() += c;
            }
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            cells.emplace_back();
        } else {
            cells.back() += c;
        }
    }
    return cells;
}

}  // namespace

// ---- session.json ---------------------------------------------------------------------------

namespace {

Json fiducialsJson(const std::vector<Fiducial>& fiducials) {
    Json a = Json::array();
    for (const Fiducial& f : fiducials) a.push_back({{"name", f.name}, {"p_W_m", {f.p_W.x(), f.p_W.y(), f.p_W.z()}}});
    return a;
}

/// The fiducials array at `path` (session.json's markers.fiducials, a fiducials file's fiducials).
std::vector<Fiducial> readFiducials(const JsonReader& in, const Json& a, const std::string& path) {
    if (!a.is_array()) in.fail(path, "an array expected");
    std::vector<Fiducial> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string at = detail::indexPath(path, i);
        static const char* const keys[] = {"name", "p_W_m"};
        in.checkObject(a[i], at, keys);
        Fiducial f;
        f.name = in.string(in.require(a[i], at, "name"), at + ".name");
        if (f.name.empty()) in.fail(at + ".name", "must not be empty");
        for (const Fiducial& g : out)
            if (g.name == f.name) in.fail(at + ".name", "repeats " + quoteExcerpt(f.name));
        f.p_W = in.vector<3>(in.require(a[i], at, "p_W_m"), at + ".p_W_m");
        if (!f.p_W.allFinite()) in.fail(at + ".p_W_m", "must be finite");
        out.push_back(std::move(f));
    }
    return out;
}

}  // namespace

std::string sessionToJson(const SessionInfo& info) {
    Json j;
    j["format"] = "ctrsense-session";
    j["format_version"] = info.formatVersion;
    j["ctrsense_version"] = info.ctrsenseVersion;
    j["start"] = {{"utc", info.startUtc}, {"steady_ns", info.startSteadyNs}};
    j["notes"] = info.notes;
    j["robot"] = Json::parse(robotToJson(info.robot));
    Json devices = Json::array();
    for (const DeviceDescription& d : info.devices)
        devices.push_back({{"name", d.name}, {"uri", d.uri}, {"kind", d.kind}, {"roles", d.roles}});
    j["rig"] = {{"name", info.rigName}, {"devices", devices}};
    const EstimatorDescription& e = info.estimator;
    j["estimator"] = {{"model", e.model},
                      {"scheme", e.scheme},
                      {"links", e.links},
                      {"gravity", e.gravity},
                      {"filter", {{"on", e.filterOn}, {"order", e.filterOrder}, {"cutoff_hz", e.filterCutoffHz}}},
                      {"sample_rate_hz", e.sampleRateHz}};
    Json markers;
    markers["frame"] = info.markerFrame;
    Json corr = Json::array();
    for (const MarkerCorrespondence& c : info.correspondence)
        corr.push_back({{"name", c.name}, {"s_from_tip_m", c.sFromTipM}});
    markers["correspondence"] = corr;
    if (info.registration) {
        const RegistrationDescription& r = *info.registration;
        Json res = Json::object();
        for (const auto& [name, value] : r.residualsM) res[name] = value;
        markers["registration"] = {{"method", r.method},
                                   {"rotation", matrixJson(r.R_WT)},
                                   {"translation_m", {r.t_WT.x(), r.t_WT.y(), r.t_WT.z()}},
                                   {"rms_residual_m", r.rmsResidualM},
                                   {"residuals_m", res},
                                   {"from", r.fromT},
                                   {"to", r.toT}};
    }
    if (!info.fiducials.empty()) markers["fiducials"] = fiducialsJson(info.fiducials);
    j["markers"] = markers;
    return j.dump(2) + "\n";
}

namespace {

SessionInfo readInfo(const Json& root, const std::string& source) {
    const JsonReader in;
    SessionInfo info;
    if (!root.is_object()) in.fail("", "a JSON object expected");
    // The version first: a newer session is refused for that reason, not for a field it added.
    const int version = integer(in, in.require(root, "", "format_version"), "format_version", 1, 1 << 30);
    if (version > kFormatVersion)
        in.fail("format_version", "the session is of format " + std::to_string(version) +
                                      ", this ctrsense reads up to " + std::to_string(kFormatVersion) +
                                      ": a newer ctrsense wrote it");
    info.formatVersion = version;
    static const char* const top[] = {"format", "format_version", "ctrsense_version", "start", "notes",
                                      "robot", "rig", "estimator", "markers"};
    in.checkObject(root, "", top);
    if (in.string(in.require(root, "", "format"), "format") != "ctrsense-session")
        in.fail("format", "\"ctrsense-session\" expected");
    if (root.contains("ctrsense_version"))
        info.ctrsenseVersion = in.string(root["ctrsense_version"], "ctrsense_version");
    const Json& start = in.require(root, "", "start");
    static const char* const startKeys[] = {"utc", "steady_ns"};
    in.checkObject(start, "start", startKeys);
    info.startUtc = in.string(in.require(start, "start", "utc"), "start.utc");
    const Json& steady = in.require(start, "start", "steady_ns");
    if (!steady.is_number_integer()) in.fail("start.steady_ns", "an integer expected");
    info.startSteadyNs = steady.get<std::int64_t>();
    if (root.contains("notes")) info.notes = in.string(root["notes"], "notes");
    try {
        info.robot = parseRobotJson(in.require(root, "", "robot").dump(), source + ": robot");
    } catch (const RobotError& e) {
        throw SessionError(e.what());
    }
    if (root.contains("rig")) {
        const Json& rig = root["rig"];
        static const char* const rigKeys[] = {"name", "devices"};
        in.checkObject(rig, "rig", rigKeys);
        if (rig.contains("name")) info.rigName = in.string(rig["name"], "rig.name");
        if (rig.contains("devices")) {
            const Json& devs = rig["devices"];
            if (!devs.is_array()) in.fail("rig.devices", "an array expected");
            for (std::size_t i = 0; i < devs.size(); ++i) {
                const std::string path = detail::indexPath("rig.devices", i);
                static const char* const devKeys[] = {"name", "uri", "kind", "roles"};
                in.checkObject(devs[i], path, devKeys);
                DeviceDescription d;
                d.name = in.string(in.require(devs[i], path, "name"), path + ".name");
                d.uri = in.string(in.require(devs[i], path, "uri"), path + ".uri");
                if (devs[i].contains("kind")) d.kind = in.string(devs[i]["kind"], path + ".kind");
                if (devs[i].contains("roles")) {
                    const Json& roles = devs[i]["roles"];
                    if (!roles.is_array()) in.fail(path + ".roles", "an array expected");
                    for (std::size_t k = 0; k < roles.size(); ++k)
                        d.roles.push_back(in.string(roles[k], detail::indexPath(path + ".roles", k)));
                }
                info.devices.push_back(std::move(d));
            }
        }
    }
    if (root.contains("estimator")) {
        const Json& e = root["estimator"];
        static const char* const keys[] = {"model", "scheme", "links", "gravity", "filter", "sample_rate_hz"};
        in.checkObject(e, "estimator", keys);
        EstimatorDescription& d = info.estimator;
        if (e.contains("model")) {
            d.model = in.string(e["model"], "estimator.model");
            if (d.model != "algorithm1" && d.model != "cosserat" && d.model != "both")
                in.fail("estimator.model", "algorithm1, cosserat or both expected");
        }
        if (e.contains("scheme")) {
            d.scheme = in.string(e["scheme"], "estimator.scheme");
            Scheme scheme{};
            if (!parseScheme(d.scheme, scheme))
                in.fail("estimator.scheme", "paper, midpoint or midpoint2 expected");
        }
        if (e.contains("links")) d.links = integer(in, e["links"], "estimator.links", 1, 100000);
        if (e.contains("gravity")) d.gravity = boolean(in, e["gravity"], "estimator.gravity");
        if (e.contains("filter")) {
            const Json& f = e["filter"];
            static const char* const fk[] = {"on", "order", "cutoff_hz"};
            in.checkObject(f, "estimator.filter", fk);
            if (f.contains("on")) d.filterOn = boolean(in, f["on"], "estimator.filter.on");
            if (f.contains("order")) d.filterOrder = integer(in, f["order"], "estimator.filter.order", 1, 8);
            if (f.contains("cutoff_hz")) {
                d.filterCutoffHz = in.number(f["cutoff_hz"], "estimator.filter.cutoff_hz");
                if (!(d.filterCutoffHz > 0)) in.fail("estimator.filter.cutoff_hz", "must be > 0");
            }
        }
        if (e.contains("sample_rate_hz")) {
            d.sampleRateHz = in.number(e["sample_rate_hz"], "estimator.sample_rate_hz");
            if (!(d.sampleRateHz >= 0)) in.fail("estimator.sample_rate_hz", "must be >= 0");
        }
    }
    if (root.contains("markers")) {
        const Json& m = root["markers"];
        static const char* const keys[] = {"frame", "correspondence", "registration", "fiducials"};
        in.checkObject(m, "markers", keys);
        if (m.contains("frame")) {
            info.markerFrame = in.string(m["frame"], "markers.frame");
            if (info.markerFrame != "world" && info.markerFrame != "tracker")
                in.fail("markers.frame", "world or tracker expected");
        }
        if (m.contains("correspondence")) {
            const Json& c = m["correspondence"];
            if (!c.is_array()) in.fail("markers.correspondence", "an array expected");
            for (std::size_t i = 0; i < c.size(); ++i) {
                const std::string path = detail::indexPath("markers.correspondence", i);
                static const char* const ck[] = {"name", "s_from_tip_m"};
                in.checkObject(c[i], path, ck);
                MarkerCorrespondence mc;
                mc.name = in.string(in.require(c[i], path, "name"), path + ".name");
                mc.sFromTipM = in.number(in.require(c[i], path, "s_from_tip_m"), path + ".s_from_tip_m");
                if (!(mc.sFromTipM >= 0)) in.fail(path + ".s_from_tip_m", "must be >= 0");
                info.correspondence.push_back(std::move(mc));
            }
        }
        if (m.contains("registration")) {
            const Json& r = m["registration"];
            const std::string path = "markers.registration";
            static const char* const rk[] = {"method", "rotation", "translation_m", "rms_residual_m",
                                             "residuals_m", "from", "to"};
            in.checkObject(r, path, rk);
            RegistrationDescription d;
            d.method = in.string(in.require(r, path, "method"), path + ".method");
            d.R_WT = in.matrix(in.require(r, path, "rotation"), path + ".rotation");
            if (!((d.R_WT.transpose() * d.R_WT - Mat3::Identity()).norm() < 1e-6) || !(d.R_WT.determinant() > 0))
                in.fail(path + ".rotation", "not a rotation (orthonormal, determinant +1)");
            d.t_WT = in.vector<3>(in.require(r, path, "translation_m"), path + ".translation_m");
            if (r.contains("rms_residual_m")) d.rmsResidualM = in.number(r["rms_residual_m"], path + ".rms_residual_m");
            if (r.contains("residuals_m")) {
                const Json& res = r["residuals_m"];
                if (!res.is_object()) in.fail(path + ".residuals_m", "an object expected");
                for (auto it = res.begin(); it != res.end(); ++it)
                    d.residualsM.emplace_back(it.key(), in.number(it.value(), detail::joinPath(path + ".residuals_m", it.key())));
            }
            if (r.contains("from")) d.fromT = in.number(r["from"], path + ".from");
            if (r.contains("to")) d.toT = in.number(r["to"], path + ".to");
            info.registration = std::move(d);
        }
        if (m.contains("fiducials")) info.fiducials = readFiducials(in, m["fiducials"], "markers.fiducials");
    }
    return info;
}

}  // namespace

SessionInfo parseSessionJson(const std::string& text, const std::string& source) {
    const std::size_t end = std::min(text.find('\0'), text.size());
    try {
        if (end < text.size())
            throw JsonFieldError("", detail::nulByteReason(text, end));
        const Json root = detail::parseStrict(text.data(), text.data() + end, 64);
        return readInfo(root, source);
    } catch (const JsonFieldError& e) {
        throw SessionError(source + ": " + e.what());
    } catch (const Json::exception& e) {
        throw SessionError(source + ": invalid JSON: " +
                           detail::printableMessage(detail::withoutExceptionId(e), 200,
                                                    detail::EscapeBytes::ControlAndNonAscii));
    }
}

void writeSessionJson(const std::string& dir, const SessionInfo& info) {
    const std::string path = join(dir, kSessionJson);
    const std::string tmp = path + ".tmp";
    const std::string text = sessionToJson(info);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw SessionError(path + ": cannot write: " + errnoText(errno));
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int e = errno;
            ::close(fd);
            ::unlink(tmp.c_str());
            throw SessionError(path + ": cannot write: " + errnoText(e));
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        const int e = errno;
        ::unlink(tmp.c_str());
        throw SessionError(path + ": cannot write: " + errnoText(e));
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const int e = errno;
        ::unlink(tmp.c_str());
        throw SessionError(path + ": cannot write: " + errnoText(e));
    }
    fsyncDir(dir);
}

SessionInfo readSessionJson(const std::string& dir) {
    const std::string path = join(dir, kSessionJson);
    std::string text;
    try {
        text = readInputFile(path);
    } catch (const InputFileError& e) {
        throw SessionError(std::string(e.what()) +
                           (e.reason().find("No such") != std::string::npos
                                ? " (not a ctrsense session: every session folder has one)"
                                : ""));
    }
    return parseSessionJson(text, path);
}

std::vector<Fiducial> parseFiducialsJson(const std::string& text, const std::string& source) {
    const std::size_t end = std::min(text.find('\0'), text.size());
    try {
        if (end < text.size()) throw JsonFieldError("", detail::nulByteReason(text, end));
        const Json root = detail::parseStrict(text.data(), text.data() + end, 16);
        const JsonReader in;
        if (!root.is_object()) in.fail("", "a JSON object expected");
        static const char* const keys[] = {"fiducials"};
        in.checkObject(root, "", keys);
        return readFiducials(in, in.require(root, "", "fiducials"), "fiducials");
    } catch (const JsonFieldError& e) {
        throw SessionError(source + ": " + e.what());
    } catch (const Json::exception& e) {
        throw SessionError(source + ": invalid JSON: " +
                           detail::printableMessage(detail::withoutExceptionId(e), 200,
                                                    detail::EscapeBytes::ControlAndNonAscii));
    }
}

std::vector<Fiducial> readFiducialsFile(const std::string& path) {
    try {
        return parseFiducialsJson(readInputFile(path), path);
    } catch (const InputFileError& e) {
        throw SessionError(e.what());
    }
}

std::vector<std::string> wrenchHeader() {
    return {"t", "fx", "fy", "fz", "mx", "my", "mz", "seq", "flags", "t_device"};
}

std::vector<std::string> configHeader(int tubes, bool commanded) {
    std::vector<std::string> h{"t"};
    for (int i = 1; i <= tubes; ++i) {
        h.push_back("alpha_" + std::to_string(i));
        h.push_back("beta_" + std::to_string(i));
    }
    if (commanded) {
        for (int i = 1; i <= tubes; ++i) {
            h.push_back("cmd_alpha_" + std::to_string(i));
            h.push_back("cmd_beta_" + std::to_string(i));
        }
    }
    h.push_back("seq");
    return h;
}

std::vector<std::string> estimatesHeader() {
    return {"t", "x", "y", "z", "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33", "status"};
}

std::vector<std::string> eventsHeader() {
    return {"t", "kind", "source", "message", "fx", "fy", "fz", "mx", "my", "mz"};
}

std::string utcNow() {
    const auto now = std::chrono::system_clock::now();
    const std::time_t secs = std::chrono::system_clock::to_time_t(now);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
    std::tm tm{};
    gmtime_r(&secs, &tm);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
    return buf;
}

// ---- SessionWriter --------------------------------------------------------------------------

SessionWriter::SessionWriter(std::string dir, const SessionInfo& info, const Options& options)
    : m_dir(std::move(dir)), m_info(info), m_options(options) {
    // A session that could not be opened again is refused before its folder exists.
    try {
        validateRobot(m_info.robot, "the session's robot");
    } catch (const RobotError& e) {
        throw SessionError(e.what());
    }
    std::error_code ec;
    if (fs::exists(m_dir, ec)) {
        if (!fs::is_directory(m_dir, ec)) throw SessionError(m_dir + ": exists and is not a folder");
        if (!fs::is_empty(m_dir, ec)) throw SessionError(m_dir + ": exists and is not empty");
    } else if (!fs::create_directories(m_dir, ec) || ec) {
        throw SessionError(m_dir + ": cannot create the folder: " + ec.message());
    }
    // The description first: a session folder is never without it.
    writeSessionJson(m_dir, m_info);
    m_wrench = std::make_unique<StreamWriter>(join(m_dir, kWrenchCsv), wrenchHeader(), true);
    m_config = std::make_unique<StreamWriter>(join(m_dir, kConfigCsv),
                                              configHeader(m_info.tubes(), options.commanded), true);
    m_markers = std::make_unique<StreamWriter>(join(m_dir, kMarkersCsv),
                                               std::vector<std::string>{"t", "marker", "x", "y", "z"},
                                               StreamWriter::FramesTag{});
    if (options.estimates)
        m_estimates = std::make_unique<StreamWriter>(join(m_dir, kEstimatesCsv), estimatesHeader(), true);
    m_events = std::make_unique<StreamWriter>(join(m_dir, kEventsCsv), eventsHeader(), false);
    fsyncDir(m_dir);
    for (int k = 0; k < kMaxMarkers; ++k) {
        const auto i = static_cast<std::size_t>(k);
        m_markerNames.push_back(i < m_info.correspondence.size() ? m_info.correspondence[i].name
                                                                 : "m" + std::to_string(k + 1));
    }
    m_row.assign(64, 0.0);
    m_text.reserve(4096);
}

SessionWriter::~SessionWriter() { close(); }

bool SessionWriter::check(StreamWriter& w) noexcept {
    if (w.failed() && m_error.empty()) m_error = w.error();
    return !failed();
}

bool SessionWriter::appendWrench(const WrenchSample& s) noexcept {
    if (failed() || m_closed) return false;
    double* r = m_row.data();
    r[0] = sessionTime(s.hostNs);
    for (int k = 0; k < 3; ++k) {
        r[1 + k] = s.raw_S.force[k];
        r[4 + k] = s.raw_S.moment[k];
    }
    r[7] = static_cast<double>(s.sequence);
    r[8] = static_cast<double>(s.flags);
    r[9] = s.t;
    m_wrench->append(r);
    return check(*m_wrench);
}

bool SessionWriter::appendConfiguration(std::int64_t hostNs, std::int64_t sequence,
                                        const Configuration& q, const Configuration* cmd) noexcept {
    if (failed() || m_closed) return false;
    const int n = m_info.tubes();
    double* r = m_row.data();
    std::size_t c = 0;
    r[c++] = sessionTime(hostNs);
    for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        r[c++] = i < q.tubeCount ? q.alpha[k] : kNaN;
        r[c++] = i < q.tubeCount ? q.beta[k] : kNaN;
    }
    if (m_options.commanded) {
        for (int i = 0; i < n; ++i) {
            const auto k = static_cast<std::size_t>(i);
            r[c++] = cmd && i < cmd->tubeCount ? cmd->alpha[k] : kNaN;
            r[c++] = cmd && i < cmd->tubeCount ? cmd->beta[k] : kNaN;
        }
    }
    r[c++] = static_cast<double>(sequence);
    m_config->append(r);
    return check(*m_config);
}

bool SessionWriter::appendMarkers(const MarkerFrame& frame) noexcept {
    if (failed() || m_closed) return false;
    // markers.csv has a text column (the marker's name): its rows are formatted here.
    const double t = sessionTime(frame.hostNs);
    double cells[5] = {t, kNaN, 0, 0, 0};  // the index's cells (the name is text)
    for (int k = 0; k < frame.count && k < kMaxMarkers; ++k) {
        const auto i = static_cast<std::size_t>(k);
        m_text.clear();
        char buf[32];
        auto real = [&](double v) {
            if (!std::isfinite(v)) return;
            const auto res = std::to_chars(buf, buf + sizeof buf, v);
            m_text.append(buf, static_cast<std::size_t>(res.ptr - buf));
        };
        real(t);
        m_text += ',';
        appendText(m_text, m_markerNames[i]);
        for (int a = 0; a < 3; ++a) {
            m_text += ',';
            real(frame.p_W[i][a]);
        }
        m_text += '\n';
        for (int a = 0; a < 3; ++a) cells[2 + a] = frame.p_W[i][a];
        if (!m_markers->appendFormatted(m_text, cells)) break;
    }
    return check(*m_markers);
}

bool SessionWriter::appendEstimate(std::int64_t hostNs, const Pose& tip, EstimateStatus status) noexcept {
    if (failed() || m_closed || !m_estimates) return false;
    double* r = m_row.data();
    r[0] = sessionTime(hostNs);
    const bool ok = status == EstimateStatus::Ok;
    for (int k = 0; k < 3; ++k) r[1 + k] = ok ? tip.p[k] : kNaN;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) r[4 + 3 * a + b] = ok ? tip.R(a, b) : kNaN;
    r[13] = static_cast<double>(static_cast<int>(status));
    m_estimates->append(r);
    return check(*m_estimates);
}

bool SessionWriter::appendEvent(std::int64_t hostNs, const std::string& kind, const std::string& source,
                                const std::string& message, const Wrench* values) noexcept {
    if (failed() || m_closed) return false;
    m_text.clear();
    appendEventRow(m_text, sessionTime(hostNs), kind, source, message, values);
    m_events->appendRaw(m_text);
    return check(*m_events);
}

bool SessionWriter::pump(std::int64_t nowNs) noexcept {
    if (failed() || m_closed) return false;
    const bool sync = nowNs - m_lastSyncNs >= m_options.syncIntervalNs;
    const bool flush = sync || nowNs - m_lastFlushNs >= m_options.flushIntervalNs;
    if (!flush) return true;
    for (StreamWriter* w : {m_wrench.get(), m_config.get(), m_markers.get(), m_estimates.get(), m_events.get()}) {
        if (!w) continue;
        if (sync ? !w->sync() : !w->flush()) return check(*w);
    }
    m_lastFlushNs = nowNs;
    if (sync) m_lastSyncNs = nowNs;
    return true;
}

bool SessionWriter::close() noexcept {
    if (m_closed) return !failed();
    m_closed = true;
    for (StreamWriter* w : {m_wrench.get(), m_config.get(), m_markers.get(), m_estimates.get(), m_events.get()}) {
        if (!w) continue;
        w->close();
        check(*w);
    }
    return !failed();
}

SessionWriter::Counts SessionWriter::counts() const noexcept {
    Counts c;
    c.wrench = m_wrench->rows();
    c.config = m_config->rows();
    c.markers = m_markers->rows();
    c.estimates = m_estimates ? m_estimates->rows() : 0;
    c.events = m_events->rows();
    for (const StreamWriter* w : {m_wrench.get(), m_config.get(), m_markers.get(), m_estimates.get(), m_events.get()})
        if (w) c.bytes += w->bytesWritten();
    return c;
}

// ---- Session --------------------------------------------------------------------------------

Session::Session(std::string dir) : m_dir(std::move(dir)) {
    std::error_code ec;
    if (!fs::is_directory(m_dir, ec)) throw SessionError(m_dir + ": no such folder");
    m_info = readSessionJson(m_dir);
    const std::string wrenchPath = join(m_dir, kWrenchCsv);
    m_wrench = std::make_unique<StreamReader>(wrenchPath);
    for (const char* c : {"t", "fx", "fy", "fz", "mx", "my", "mz"})
        if (m_wrench->column(c) < 0) throw SessionError(wrenchPath + ": no column " + c);
    const std::string configPath = join(m_dir, kConfigCsv);
    if (fs::exists(configPath, ec)) {
        m_config = std::make_unique<StreamReader>(configPath);
        for (int i = 1; i <= m_info.tubes(); ++i)
            for (const std::string& c : {"alpha_" + std::to_string(i), "beta_" + std::to_string(i)})
                if (m_config->column(c) < 0)
                    throw SessionError(configPath + ": no column " + c + ": the robot of session.json has " +
                                       std::to_string(m_info.tubes()) + " tubes");
        const std::string extra = "alpha_" + std::to_string(m_info.tubes() + 1);
        if (m_config->column(extra) >= 0)
            throw SessionError(configPath + ": column " + extra + ": the robot of session.json has only " +
                               std::to_string(m_info.tubes()) + " tubes");
    }
    const std::string estimatesPath = join(m_dir, kEstimatesCsv);
    if (fs::exists(estimatesPath, ec)) m_estimates = std::make_unique<StreamReader>(estimatesPath);
    const std::string markersPath = join(m_dir, kMarkersCsv);
    if (fs::exists(markersPath, ec)) {
        // Tolerant: a markers.csv that cannot be read leaves the session open without markers.
        try {
            m_markers = std::make_unique<MarkerStream>(markersPath);
        } catch (const SessionError& e) {
            m_markersError = e.what();
            m_warnings.push_back(m_markersError);
        }
    }
    for (const StreamReader* s : std::initializer_list<const StreamReader*>{m_wrench.get(), m_config.get(), m_estimates.get(), markerRows()})
        if (s && !s->indexNote().empty() && s->indexNote() != "no index")
            m_warnings.push_back(s->path() + ".index: " + s->indexNote());
}

Session::~Session() = default;

const StreamReader* Session::markerRows() const { return m_markers ? &m_markers->rows() : nullptr; }

bool Session::indexesComplete() const {
    for (const StreamReader* s : std::initializer_list<const StreamReader*>{m_wrench.get(), m_config.get(), m_estimates.get(), markerRows()})
        if (s && !s->indexComplete()) return false;
    return true;
}

bool Session::buildIndexes(const std::function<bool(double)>& progress, bool writeSidecars) {
    std::uint64_t total = 0, done = 0;
    StreamReader* markerStream = m_markers ? &m_markers->rows() : nullptr;
    for (const StreamReader* s : std::initializer_list<const StreamReader*>{m_wrench.get(), m_config.get(), m_estimates.get(), markerRows()})
        if (s) total += s->fileBytes() - s->indexedBytes();
    for (StreamReader* s : {m_wrench.get(), m_config.get(), m_estimates.get(), markerStream}) {
        if (!s || s->indexComplete()) continue;
        const std::uint64_t from = s->indexedBytes(), size = s->fileBytes() - from;
        const bool ok = s->extendIndex(
            [&](double f) {
                if (!progress || total == 0) return true;
                return progress((static_cast<double>(done) + f * static_cast<double>(size)) /
                                static_cast<double>(total));
            },
            writeSidecars);
        done += size;
        if (!ok) return false;
    }
    return true;
}

std::vector<RecordedTare> recordedTares(const std::vector<SessionEvent>& events) {
    std::vector<RecordedTare> out;
    for (const SessionEvent& e : events)
        if (e.kind == "tare" && e.values) out.push_back({e.t, *e.values});
    std::stable_sort(out.begin(), out.end(),
                     [](const RecordedTare& a, const RecordedTare& b) { return a.t < b.t; });
    return out;
}

std::vector<SessionEvent> Session::readEvents() {
    std::vector<SessionEvent> events;
    const std::string path = join(m_dir, kEventsCsv);
    std::error_code ec;
    if (!fs::exists(path, ec)) return events;
    std::string text;
    try {
        text = readInputFile(path, 256u << 20);
    } catch (const InputFileError& e) {
        m_warnings.push_back(e.what());
        return events;
    }
    std::size_t start = 0, line = 0;
    while (start < text.size()) {
        std::size_t nl = text.find('\n', start);
        const bool torn = nl == std::string::npos;
        if (torn) nl = text.size();
        std::string_view row(text.data() + start, nl - start);
        start = nl + 1;
        if (++line == 1) continue;  // header
        if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
        if (row.empty()) continue;
        const std::string where = path + ":" + std::to_string(line) + ": ";
        if (torn) {
            m_warnings.push_back(where + "the last line has no line end (a recording cut short): dropped");
            break;
        }
        const std::vector<std::string> cells = splitQuoted(row);
        if (cells.size() != 10) {
            m_warnings.push_back(where + "expected 10 cells, got " + std::to_string(cells.size()) + ": row skipped");
            continue;
        }
        SessionEvent ev;
        double v[7];
        bool ok = true;
        int values = 0;
        for (std::size_t k = 0; k < 7 && ok; ++k) {
            const std::string& cell = cells[k == 0 ? 0 : k + 3];
            v[k] = kNaN;
            if (cell.empty()) {
                ok = k != 0;
                continue;
            }
            const auto r = std::from_chars(cell.data(), cell.data() + cell.size(), v[k]);
            ok = r.ec == std::errc() && r.ptr == cell.data() + cell.size() && std::isfinite(v[k]);
            if (k > 0) ++values;
        }
        if (!ok) {
            m_warnings.push_back(where + "a time or value that is not a number: row skipped");
            continue;
        }
        ev.t = v[0];
        ev.kind = cells[1];
        ev.source = cells[2];
        ev.message = cells[3];
        if (values == 6) ev.values = Wrench{Vec3(v[1], v[2], v[3]), Vec3(v[4], v[5], v[6])};
        events.push_back(std::move(ev));
    }
    return events;
}

std::vector<std::string> Session::warnings() const {
    std::vector<std::string> all = m_warnings;
    for (const StreamReader* s : std::initializer_list<const StreamReader*>{m_wrench.get(), m_config.get(), m_estimates.get(), markerRows()})
        if (s) all.insert(all.end(), s->warnings().begin(), s->warnings().end());
    return all;
}

// ---- cropSession ----------------------------------------------------------------------------

namespace {

/// Copies the rows of `in` with from <= t <= to into a new stream at `path`; with keepBefore,
/// also the last row before `from`. Returns the rows written.
std::uint64_t cropStream(StreamReader& in, double from, double to, bool keepBefore, const std::string& path) {
    if (!in.indexComplete()) in.extendIndex({}, false);
    StreamWriter out(path, in.header(), true);
    const std::size_t n = in.columns();
    std::vector<double> rows;
    if (in.blockCount() == 0) {
        out.close();
        return 0;
    }
    std::size_t b = in.blockAt(from);
    if (keepBefore) {
        // The row in force at `from`: the last one before it (in this block or the one before).
        rows.clear();
        in.readBlock(b, rows);
        const double* last = nullptr;
        for (std::size_t i = 0; i * n < rows.size() && rows[i * n] < from; ++i) last = &rows[i * n];
        if (!last && b > 0) {
            std::vector<double> prev;
            in.readBlock(b - 1, prev);
            if (!prev.empty()) {
                rows.assign(prev.end() - static_cast<std::ptrdiff_t>(n), prev.end());
                last = rows.data();
            }
        }
        if (last) {
            const std::vector<double> keep(last, last + n);
            out.append(keep.data());
        }
    }
    for (; b < in.blockCount() && in.block(b).t0 <= to; ++b) {
        rows.clear();
        in.readBlock(b, rows);
        for (std::size_t i = 0; i * n < rows.size(); ++i) {
            const double t = rows[i * n];
            if (t >= from && t <= to) out.append(&rows[i * n]);
        }
        if (out.failed()) break;
    }
    if (!out.close()) throw SessionError(out.error());
    return out.rows();
}

/// Copies the marker frames with from <= t <= to into a new markers.csv (and its index) at
/// `path`, a block at a time, each frame with every marker known by then (MarkerStream::names).
std::uint64_t cropMarkers(MarkerStream& in, double from, double to, const std::string& path) {
    StreamReader& rows = in.rows();
    if (!rows.indexComplete()) rows.extendIndex({}, false);
    StreamWriter out(path, {"t", "marker", "x", "y", "z"}, StreamWriter::FramesTag{});
    std::string line;
    for (std::size_t b = rows.blockCount() > 0 ? rows.blockAt(from) : 0;
         b < rows.blockCount() && rows.block(b).t0 <= to && !out.failed(); ++b) {
        const MarkerSeries part = in.readFrames(b);
        for (std::size_t f = 0; f < part.frames(); ++f) {
            if (part.t[f] < from || part.t[f] > to) continue;
            for (std::size_t k = 0; k < part.markers(); ++k) {
                const Vec3& p = part.at(f, k);
                line.clear();
                appendMarkerCsvRow(line, part.t[f], part.names[k], p);
                const bool seen = p.allFinite();  // else the row is occluded, its x, y, z empty
                const double cells[5] = {part.t[f], kNaN, seen ? p.x() : kNaN, seen ? p.y() : kNaN,
                                         seen ? p.z() : kNaN};
                out.appendFormatted(line, cells);
            }
        }
    }
    if (!out.close()) throw SessionError(out.error());
    return out.rows();
}

}  // namespace

CropCounts cropSession(const std::string& src, double fromT, double toT, const std::string& dst) {
    if (!(fromT <= toT)) throw SessionError("crop: the range's start is after its end");
    Session s(src);
    if (!s.indexesComplete()) s.buildIndexes({}, false);
    const double first = s.wrench().firstT(), last = s.wrench().lastT();
    if (!(toT >= first && fromT <= last)) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "crop: [%g, %g] s lies outside the session's wrench data [%g, %g] s",
                      fromT, toT, first, last);
        throw SessionError(src + ": " + buf);
    }
    std::error_code ec;
    if (fs::exists(dst, ec) && (!fs::is_directory(dst, ec) || !fs::is_empty(dst, ec)))
        throw SessionError(dst + ": exists and is not empty");
    fs::create_directories(dst, ec);
    if (ec) throw SessionError(dst + ": cannot create the folder: " + ec.message());
    SessionInfo info = s.info();
    char range[160];
    std::snprintf(range, sizeof range, " [%.17g, %.17g] s", fromT, toT);
    info.notes += (info.notes.empty() ? "" : "\n") + std::string("cropped from ") + src + range;
    writeSessionJson(dst, info);
    CropCounts c;
    c.wrench = cropStream(s.wrench(), fromT, toT, false, join(dst, kWrenchCsv));
    if (s.config()) c.config = cropStream(*s.config(), fromT, toT, true, join(dst, kConfigCsv));
    if (s.estimates()) c.estimates = cropStream(*s.estimates(), fromT, toT, false, join(dst, kEstimatesCsv));
    if (!s.markersError().empty()) throw SessionError(s.markersError());
    if (MarkerStream* m = s.markers()) c.markers = cropMarkers(*m, fromT, toT, join(dst, kMarkersCsv));
    {
        StreamWriter ev(join(dst, kEventsCsv), eventsHeader(), false);
        std::string line;
        const std::vector<SessionEvent> events = s.readEvents();
        // The tare in force at fromT (recorded before the range) stays the crop's first tare
        // event, at its own time: the crop replays and re-estimates tared as the original.
        const SessionEvent* carried = nullptr;
        for (const SessionEvent& e : events)
            if (e.kind == "tare" && e.values && tareInForce(RecordedTare{e.t, *e.values}, fromT) &&
                (!carried || e.t >= carried->t))
                carried = &e;
        if (carried) {
            appendEventRow(line, carried->t, carried->kind, carried->source, carried->message, &*carried->values);
            ev.appendRaw(line);
        }
        for (const SessionEvent& e : events) {
            if (e.t < fromT || e.t > toT) continue;
            line.clear();
            appendEventRow(line, e.t, e.kind, e.source, e.message, e.values ? &*e.values : nullptr);
            ev.appendRaw(line);
        }
        if (!ev.close()) throw SessionError(ev.error());
        c.events = ev.rows();
    }
    fsyncDir(dst);
    return c;
}

}  // namespace ctr::session
