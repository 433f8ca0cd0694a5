#include "cli.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <system_error>

#include "ctr/butterworth.h"
#include "ctr/chunk_pipeline.h"
#include "ctr/csv.h"
#include "ctr/robot.h"
#include "ctr/sample_gate.h"
#include "ctr/sample_pipeline.h"
#include "ctr/text.h"

// The project version lives in the top-level CMakeLists.txt; the tool's target does not pass it
// down, so this copy must follow it.
#ifndef CTRSENSE_VERSION
#define CTRSENSE_VERSION "0.1.0"
#endif

namespace ctr::cli {

namespace {

std::string quoted(std::string_view text) { return quoteExcerpt(text); }

std::string oneLine(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    std::replace(text.begin(), text.end(), '\r', ' ');
    return text;
}

/// Buffered output to a file, for streams of any length: 1 MiB chunks, every write checked, so
/// a full disk is an error naming the file (never a silently short file).
class OutputFile {
public:
    explicit OutputFile(const std::string& path)
        : m_path(path), m_file(std::fopen(path.c_str(), "wb"), &std::fclose) {
        if (!m_file) fail(errno);
        m_buffer.reserve(kChunk + 4096);
    }
    std::string& buffer() { return m_buffer; }
    /// Appends text; writes the buffer out once it holds a chunk.
    void write(std::string_view text) {
        m_buffer.append(text);
        maybeFlush();
    }
    /// Writes the buffer out once it holds a chunk.
    void maybeFlush() {
        if (m_buffer.size() >= kChunk) flush();
    }
    void close() {
        flush();
        // fclose flushes the C library's own buffer: a full disk may only show up here.
        if (std::fclose(m_file.release()) != 0) fail(errno);
    }

private:
    static constexpr std::size_t kChunk = std::size_t{1} << 20;
    void flush() {
        if (!m_buffer.empty() &&
            std::fwrite(m_buffer.data(), 1, m_buffer.size(), m_file.get()) != m_buffer.size()) {
            fail(errno);
        }
        m_buffer.clear();
    }
    [[noreturn]] void fail(int error) const {
        throw std::runtime_error(m_path + ": cannot write file: " +
                                 std::generic_category().message(error));
    }
    std::string m_path;
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> m_file;
    std::string m_buffer;
};

/// A stream file read row by row, with its time column checked: finite and strictly increasing.
class TimedStream {
public:
    TimedStream(const std::string& path, const char* what)
        : m_reader(path), m_what(what), m_tCol(static_cast<std::size_t>(m_reader.column("t"))) {}
    CsvReader& reader() { return m_reader; }
    /// The next row, or false at the end. Throws CsvError naming the line for a bad t.
    bool next(std::vector<double>& row) {
        if (!m_reader.next(row)) {
            if (m_rows == 0)
                throw CsvError(m_reader.source() + ": no data rows in the " + m_what + " file");
            return false;
        }
        const double t = row[m_tCol];
        const std::string where = m_reader.source() + ":" + std::to_string(m_reader.line()) + ": ";
        if (!std::isfinite(t)) throw CsvError(where + "t is missing (empty cell)");
        if (m_rows > 0 && !(t > m_lastT)) {
            throw CsvError(where + "t must be strictly increasing, got " + formatShort(t) +
                           " s after " + formatShort(m_lastT) + " s");
        }
        m_lastT = t;
        ++m_rows;
        return true;
    }
    double t(const std::vector<double>& row) const { return row[m_tCol]; }

private:
    CsvReader m_reader;
    std::string m_what;
    std::size_t m_tCol;
    double m_lastT = 0;
    std::size_t m_rows = 0;
};

/// Rows per chunk of a stream (ChunkPipeline): ~1 MB of text, a few ms of work per stage. The
/// first chunk's times give the sample rate for the filter's design.
constexpr std::size_t kChunkRows = 8192;

/// The configuration stream under a zero-order hold: the row in force at time t is the last
/// with t_config <= t (the first row before that). Reads ahead one row.
class HeldConfiguration {
public:
    HeldConfiguration(const std::string& path, const Robot& robot)
        : m_stream(path, "configuration"), m_tubes(robot.tubeCount()) {
        const CsvReader& r = m_stream.reader();
        // A file written for a robot with other tubes must not be silently cut down.
        for (const std::string& name : r.header()) {
            for (const char* prefix : {"alpha_", "beta_"}) {
                const std::string_view p(prefix);
                if (name.size() <= p.size() || name.compare(0, p.size(), p) != 0) continue;
                int k = 0;
                const char* first = name.data() + p.size();
                const char* last = name.data() + name.size();
                const auto [ptr, ec] = std::from_chars(first, last, k);
                if (ec != std::errc() || ptr != last || k < 1 || k > m_tubes) {
                    throw CsvError(r.source() + ": has a column " + quoted(name) +
                                   " but the robot has " + std::to_string(m_tubes) +
                                   (m_tubes == 1 ? " tube" : " tubes"));
                }
            }
        }
        for (int i = 0; i < m_tubes; ++i) {
            const std::string k = std::to_string(i + 1);
            m_alpha[static_cast<std::size_t>(i)] = static_cast<std::size_t>(r.column("alpha_" + k));
            m_beta[static_cast<std::size_t>(i)] = static_cast<std::size_t>(r.column("beta_" + k));
        }
        m_stream.next(m_row);  // throws if there is no row at all
        take();
        m_haveNext = m_stream.next(m_nextRow);
    }
    /// The configuration in force at t (t non-decreasing from call to call).
    const Configuration& at(double t) {
        while (m_haveNext && m_stream.t(m_nextRow) <= t) {
            std::swap(m_row, m_nextRow);
            take();
            m_haveNext = m_stream.next(m_nextRow);
        }
        return m_q;
    }

private:
    void take() {
        m_q.tubeCount = m_tubes;
        for (std::size_t i = 0; i < static_cast<std::size_t>(m_tubes); ++i) {
            // Empty cells read as NaN: the estimator reports those samples, it does not stop.
            m_q.alpha[i] = m_row[m_alpha[i]];
            m_q.beta[i] = m_row[m_beta[i]];
        }
    }
    TimedStream m_stream;
    int m_tubes;
    std::array<std::size_t, kMaxTubes> m_alpha{}, m_beta{};
    std::vector<double> m_row, m_nextRow;
    bool m_haveNext = false;
    Configuration m_q;
};

EstimatorWorkspace makeWorkspace(const Robot& robot, const EstimatorOptions& options) {
    try {
        return EstimatorWorkspace(robot, options);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--links: ") + e.what());
    }
}

int runSingle(const EstimateArgs& args, std::ostream& out) {
    // The wrench does not depend on the robot: report a bad number before reading any file.
    const Wrench w = parseWrench(*args.wrenchText);
    const Robot robot = loadRobotFile(args.robotPath);
    const Configuration q = parseConfiguration(*args.configText, robot.tubeCount());
    const ConfigCheck check = checkConfiguration(robot, q);
    if (!check.ok()) throw UsageError("--config: " + describe(check, robot, q));

    if (args.model == EstimatorModel::Cosserat) {
        const Wrench w_B = args.wrenchFrame == WrenchFrame::Sensor ? robot.sensor.toBase(w) : w;
        const Backbone b = solveCosseratInverse(robot, q, w_B, args.estimator.gravity);
        writeText(shapeCsv(robot, b, args.frame), args.outPath, out);
        return kExitOk;
    }

    EstimatorWorkspace ws = makeWorkspace(robot, args.estimator);
    const EstimateResult result = args.wrenchFrame == WrenchFrame::Sensor
                                      ? estimateFromSensor(robot, q, w, ws)
                                      : estimate(robot, q, w, ws);
    if (!result.ok())
        throw std::runtime_error("estimate not valid: " + describe(result, robot));

    const std::string text = shapeCsv(robot, ws.backbone, args.frame);
    writeText(text, args.outPath, out);
    return kExitOk;
}

/// One chunk of a stream in flight (a ChunkPipeline slot). Buffers keep their capacity.
struct StreamChunk {
    struct Sample {
        double t = 0;
        Configuration q;
        EstimateStatus status = EstimateStatus::Ok;  // the gate's
        Wrench filtered_B;
    };
    CsvLines lines;              // read
    std::vector<double> cells;   // parsed: rows x columns
    std::vector<Sample> samples; // conditioned, in order
    std::string text;            // estimated and formatted
    StatusCounts counts;
    bool haveBad = false;  // the chunk's first sample that is not ok
    double badT = 0;
    std::string badWhy;
};

/// The rate the filter is designed for: --sample-rate, checked against the stream's median
/// step, or the median step itself.
double filterRate(const EstimateArgs& args, const StreamChunk& first, std::size_t tCol,
                  std::size_t columns, const std::string& wrenchPath) {
    const std::size_t n = first.lines.size();
    std::vector<double> t(n);
    for (std::size_t i = 0; i < n; ++i) t[i] = first.cells[i * columns + tCol];
    if (n < 2) {
        if (args.sampleRateHz) return *args.sampleRateHz;
        throw UsageError("--filter needs at least two wrench samples (sample rate)");
    }
    const double measured = 1.0 / medianStep(t);
    if (!args.sampleRateHz) return measured;
    const double given = *args.sampleRateHz;
    if (!(std::abs(measured - given) <= kRateTolerance * given)) {
        throw std::runtime_error("--sample-rate " + formatShort(given) + " Hz, but " + wrenchPath +
                                 " is sampled at " + formatShort(measured) +
                                 " Hz (the median step of its first " + std::to_string(n) +
                                 " rows): a filter designed for the wrong rate has the wrong "
                                 "cutoff");
    }
    return given;
}

int runStream(const EstimateArgs& args, std::ostream& out) {
    const Robot robot = loadRobotFile(args.robotPath);
    const std::string& wrenchPath = *args.wrenchCsv;
    CsvReader wrenches(wrenchPath);
    const std::size_t columns = wrenches.header().size();
    const auto tCol = static_cast<std::size_t>(wrenches.column("t"));
    std::array<std::size_t, 6> wCol{};
    {
        const std::array<const char*, 6> names{"fx", "fy", "fz", "mx", "my", "mz"};
        for (std::size_t k = 0; k < 6; ++k)
            wCol[k] = static_cast<std::size_t>(wrenches.column(names[k]));
    }
    HeldConfiguration configs(*args.configCsv, robot);
    // Checked before any row is read: a bad --links is a usage error.
    (void)makeWorkspace(robot, args.estimator);

    const bool sensorFrame = args.wrenchFrame == WrenchFrame::Sensor;
    const bool worldFrame = args.frame == OutputFrame::World;
    const bool cosserat = args.model == EstimatorModel::Cosserat;
    SamplePipelineOptions options;
    options.estimator = args.estimator;
    options.model = args.model;
    options.calibrate = sensorFrame;
    options.filter.on = args.filter.has_value();
    if (args.filter) {
        options.filter.order = args.filter->order;
        options.filter.cutoffHz = args.filter->cutoffHz;
    }
    options.fullScale = args.fullScale;
    // Built when the first chunk's times give the sample rate.
    std::optional<SamplePipeline> pipeline;

    const int threads = args.threads.value_or(0) > 0 ? *args.threads : hardwareThreads();
    const ChunkPipeline chunks(threads, threads + 2);
    std::vector<StreamChunk> slots(static_cast<std::size_t>(chunks.slotCount()));
    // Per thread: its own workspaces for the estimate stage.
    std::vector<std::optional<EstimatorWorkspace>> workspaces(static_cast<std::size_t>(threads));
    std::vector<std::optional<EstimatorWorkspace>> pairWorkspaces(static_cast<std::size_t>(threads));
    std::vector<std::optional<CosseratWorkspace>> cosseratWorkspaces(
        static_cast<std::size_t>(threads));

    OutputFile file(*args.outPath);
    file.buffer() += "t,";
    file.buffer() += kPoseHeader;
    file.buffer() += ",status\n";

    StatusCounts counts;
    std::size_t n = 0;
    double lastT = 0;
    bool haveBad = false;
    double firstBadT = 0;
    std::string firstBadWhy;
    const auto start = std::chrono::steady_clock::now();

    // Read (in order): raw lines only.
    const ChunkPipeline::Source read = [&](std::size_t chunk, std::size_t slot, int) {
        StreamChunk& c = slots[slot];
        c.lines.clear();
        const std::size_t rows = wrenches.nextLines(c.lines, kChunkRows);
        if (rows == 0 && chunk == 0)
            throw CsvError(wrenches.source() + ": no data rows in the wrench file");
        return rows > 0;
    };
    // Parse (in parallel): the costly part of reading.
    const auto parse = [&](std::size_t, std::size_t slot, int) {
        StreamChunk& c = slots[slot];
        c.cells.resize(c.lines.size() * columns);
        for (std::size_t i = 0; i < c.lines.size(); ++i)
            wrenches.parseLine(c.lines, i, c.cells.data() + i * columns);
    };
    // Condition (in order): time checks, the configuration in force, calibration, gate, filter.
    const auto condition = [&](std::size_t chunk, std::size_t slot, int) {
        StreamChunk& c = slots[slot];
        if (chunk == 0) {
            SamplePipelineOptions o = options;
            if (o.filter.on) {
                o.filter.sampleRateHz = filterRate(args, c, tCol, columns, wrenchPath);
                const std::string error = SamplePipeline::validate(o);
                if (!error.empty()) {
                    throw UsageError("--filter: " + error + " (" + wrenchPath + " is sampled at " +
                                     formatShort(o.filter.sampleRateHz) + " Hz)");
                }
            }
            pipeline.emplace(robot, o);
        }
        c.samples.resize(c.lines.size());
        for (std::size_t i = 0; i < c.lines.size(); ++i) {
            const double* row = c.cells.data() + i * columns;
            const double t = row[tCol];
            // The message's "<file>:<line>: " only when there is an error: this stage is the
            // stream's serial part, and a string per row would cost every thread its time.
            const auto where = [&] {
                return wrenches.source() + ":" + std::to_string(c.lines.lines[i]) + ": ";
            };
            if (!std::isfinite(t)) throw CsvError(where() + "t is missing (empty cell)");
            if (n > 0 && !(t > lastT)) {
                throw CsvError(where() + "t must be strictly increasing, got " + formatShort(t) +
                               " s after " + formatShort(lastT) + " s");
            }
            lastT = t;
            ++n;
            StreamChunk::Sample& sample = c.samples[i];
            sample.t = t;
            sample.q = configs.at(t);
            Wrench raw;
            raw.force = Vec3(row[wCol[0]], row[wCol[1]], row[wCol[2]]);
            raw.moment = Vec3(row[wCol[3]], row[wCol[4]], row[wCol[5]]);
            const ConditionedSample& conditioned = pipeline->condition(raw, sample.q);
            sample.status = conditioned.status;
            sample.filtered_B = conditioned.filtered_B;
        }
    };
    // Estimate and format (in parallel): each thread with its own workspaces. Algorithm 1 takes
    // consecutive samples two at a time (estimatePair: the same values as one by one, in about
    // the time of one); the pairs start at each chunk's first sample, whatever the threads.
    const auto estimateChunk = [&](std::size_t, std::size_t slot, int thread) {
        StreamChunk& c = slots[slot];
        const auto k = static_cast<std::size_t>(thread);
        if (!workspaces[k]) workspaces[k].emplace(pipeline->makeEstimatorWorkspace());
        if (!pairWorkspaces[k]) pairWorkspaces[k].emplace(pipeline->makeEstimatorWorkspace());
        EstimatorWorkspace* const ws[2] = {&*workspaces[k], &*pairWorkspaces[k]};
        if (cosserat) {
            if (!cosseratWorkspaces[k]) cosseratWorkspaces[k].emplace(pipeline->makeCosseratWorkspace());
            // Warm started within a chunk, cold at its first sample: the same for any thread
            // count.
            cosseratWorkspaces[k]->clearWarmStart();
        }
        c.text.clear();
        c.counts = StatusCounts{};
        c.haveBad = false;
        // Appends one sample's row; result and backbone are Algorithm 1's when it ran.
        const auto emit = [&](const StreamChunk::Sample& sample, EstimateStatus status,
                              const EstimateResult& result, const Pose* X) {
            c.counts.add(status);
            if (status != EstimateStatus::Ok && !c.haveBad) {
                c.haveBad = true;
                c.badT = sample.t;
                c.badWhy = status == EstimateStatus::InvalidConfiguration
                               ? describe(result.config, robot, sample.q)
                           : status == EstimateStatus::BeyondStrain ||
                                   status == EstimateStatus::BeyondLinkBound
                               ? describe(result, robot)
                               : std::string(toString(status));
            }
            appendNumber(c.text, sample.t);
            if (X) {
                appendPose(c.text, X->p, X->R);
            } else {
                c.text += ",,,,,,,,,,,,";  // 12 empty cells: no valid pose, never zeros
            }
            c.text += ',';
            c.text += statusWord(status);
            c.text += '\n';
        };
        const auto tipOf = [&](const EstimatorWorkspace& w) {
            const int last = w.backbone.count - 1;
            return worldFrame ? worldPose(robot, w.backbone, last) : w.backbone.pose_B(last);
        };
        const std::size_t count = c.samples.size();
        for (std::size_t i = 0; i < count; ++i) {
            const StreamChunk::Sample& sample = c.samples[i];
            if (sample.status != EstimateStatus::Ok) {
                emit(sample, sample.status, EstimateResult{}, nullptr);
            } else if (cosserat) {
                const CosseratSolution& sol =
                    pipeline->solveCosserat(sample.q, sample.filtered_B, *cosseratWorkspaces[k]);
                EstimateResult result;
                result.config = sol.config;
                const EstimateStatus status = toEstimateStatus(sol.status);
                const Pose X = worldFrame ? robot.X_WB.compose(sol.tipPose_B) : sol.tipPose_B;
                emit(sample, status, result, status == EstimateStatus::Ok ? &X : nullptr);
            } else if (i + 1 < count && c.samples[i + 1].status == EstimateStatus::Ok) {
                const StreamChunk::Sample& next = c.samples[i + 1];
                const std::array<EstimateResult, 2> r = pipeline->estimateAlgorithm1Pair(
                    sample.q, sample.filtered_B, *ws[0], next.q, next.filtered_B, *ws[1]);
                for (int a = 0; a < 2; ++a) {
                    const EstimateResult& ra = r[static_cast<std::size_t>(a)];
                    const Pose X = ra.ok() ? tipOf(*ws[a]) : Pose{};
                    emit(c.samples[i + static_cast<std::size_t>(a)], ra.status, ra,
                         ra.ok() ? &X : nullptr);
                }
                ++i;
            } else {
                const EstimateResult result =
                    pipeline->estimateAlgorithm1(sample.q, sample.filtered_B, *ws[0]);
                const Pose X = result.ok() ? tipOf(*ws[0]) : Pose{};
                emit(sample, result.status, result, result.ok() ? &X : nullptr);
            }
        }
    };
    // Write (in order).
    const auto write = [&](std::size_t, std::size_t slot, int) {
        StreamChunk& c = slots[slot];
        file.write(c.text);
        for (int i = 0; i < kEstimateStatusCount; ++i) {
            const auto st = static_cast<EstimateStatus>(i);
            counts.add(st, c.counts[st]);
        }
        if (c.haveBad && !haveBad) {
            haveBad = true;
            firstBadT = c.badT;
            firstBadWhy = c.badWhy;
        }
    };
    using Order = ChunkPipeline::Order;
    chunks.run(read, {{Order::Parallel, parse},
                      {Order::Serial, condition},
                      {Order::Parallel, estimateChunk},
                      {Order::Serial, write}});
    file.close();
    const auto stop = std::chrono::steady_clock::now();

    std::string summary = std::to_string(counts.notOk()) + " of " + std::to_string(n) +
                          " samples not ok";
    if (counts.notOk()) {
        summary += " (";
        bool first = true;
        for (int i = 1; i < kEstimateStatusCount; ++i) {
            const auto st = static_cast<EstimateStatus>(i);
            if (!counts[st]) continue;
            if (!first) summary += ", ";
            summary += std::to_string(counts[st]) + " " + statusWord(st);
            first = false;
        }
        summary += "); first at t = " + formatShort(firstBadT) + " s: " + oneLine(firstBadWhy);
    }
    const double seconds = std::chrono::duration<double>(stop - start).count();
    const double rate = seconds > 0 ? static_cast<double>(n) / seconds : 0.0;
    char rateLine[128];
    std::snprintf(rateLine, sizeof rateLine, "%zu samples in %.6g s: %.0f samples/s", n, seconds,
                  rate);
    out << summary << '\n' << rateLine << '\n';
    return kExitOk;
}

int runEstimate(const std::vector<std::string>& rest, std::ostream& out) {
    const EstimateArgs args = parseEstimateArgs(rest);
    if (args.help) {
        out << estimateUsage();
        return kExitOk;
    }
    return args.isStream() ? runStream(args, out) : runSingle(args, out);
}

int dispatch(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    if (args.empty()) throw UsageError("no command given (see 'ctrsense-cli --help')");
    const std::string& command = args.front();
    if (command == "--help" || command == "-h" || command == "help") {
        out << mainUsage();
        return kExitOk;
    }
    if (command == "--version") {
        out << "ctrsense-cli " << CTRSENSE_VERSION << '\n';
        return kExitOk;
    }
    if (command == "estimate") return runEstimate({args.begin() + 1, args.end()}, out);
    if (command == "simulate") return runSimulate({args.begin() + 1, args.end()}, out);
    if (command == "accuracy-study") return runAccuracyStudy({args.begin() + 1, args.end()}, out);
    if (command == "devices") return runDevices({args.begin() + 1, args.end()}, out, err);
    if (command == "stream") return runStreamDevices({args.begin() + 1, args.end()}, out, err);
    if (command == "drive") return runDrive({args.begin() + 1, args.end()}, out, err);
    if (command == "record") return runRecord({args.begin() + 1, args.end()}, out, err);
    if (command == "sweep") return runSweep({args.begin() + 1, args.end()}, out, err);
    if (command == "crop") return runCrop({args.begin() + 1, args.end()}, out);
    if (command == "import") return runImport({args.begin() + 1, args.end()}, out, err);
    if (command == "evaluate") return runEvaluate({args.begin() + 1, args.end()}, out, err);
    if (command == "register") return runRegister({args.begin() + 1, args.end()}, out, err);
    if (command == "reestimate") return runReestimate({args.begin() + 1, args.end()}, out, err);
    if (command == "export-backbone") return runExportBackbone({args.begin() + 1, args.end()}, out, err);
    if (command == "study") return runStudy({args.begin() + 1, args.end()}, out, err);
    // issue 12: exports
    if (command == "screenshot") return runScreenshot({args.begin() + 1, args.end()}, out, err);
    if (command == "plot") return runPlot({args.begin() + 1, args.end()}, out, err);  // issue 12
    if (command == "video") return runVideo({args.begin() + 1, args.end()}, out, err);  // issue 12
    if (command == "report") return runReport({args.begin() + 1, args.end()}, out, err);  // issue 12
    if (!command.empty() && command.front() == '-')
        throw UsageError("unknown option " + quoted(command) + " (see 'ctrsense-cli --help')");
    throw UsageError("unknown command " + quoted(command) + " (see 'ctrsense-cli --help')");
}

void report(std::ostream& err, const char* message) noexcept {
    try {
        err << "ctrsense-cli: " << oneLine(message) << '\n';
        err.flush();
    } catch (...) {
        // Nothing is left to report with; the exit code still says it failed.
    }
}

}  // namespace

/// Appends the 3 position and 9 rotation cells (row-major) of a pose, each preceded by a comma.
void appendPose(std::string& out, const Vec3& p, const Mat3& R) {
    for (int i = 0; i < 3; ++i) {
        out += ',';
        appendNumber(out, p[i]);
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            out += ',';
            appendNumber(out, R(r, c));
        }
    }
}

/// Writes the whole text to the file, or to `out` when there is no path. Throws
/// std::runtime_error naming the file and the system's reason.
void writeText(const std::string& text, const std::optional<std::string>& path, std::ostream& out) {
    if (!path) {
        out.write(text.data(), static_cast<std::streamsize>(text.size()));
        out.flush();
        if (!out) throw std::runtime_error("cannot write to standard output");
        return;
    }
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path->c_str(), "wb"),
                                                         &std::fclose);
    if (!file) {
        throw std::runtime_error(*path +
                                 ": cannot write file: " + std::generic_category().message(errno));
    }
    const std::size_t written = std::fwrite(text.data(), 1, text.size(), file.get());
    // fclose flushes: a full disk may only show up there.
    const int closeResult = std::fclose(file.release());
    if (written != text.size() || closeResult != 0) {
        throw std::runtime_error(*path +
                                 ": cannot write file: " + std::generic_category().message(errno));
    }
}

std::string shapeCsv(const Robot& robot, const Backbone& b, OutputFrame frame) {
    std::string text;
    text.reserve(static_cast<std::size_t>(b.count) * 300 + 64);
    text += "s,";
    text += kPoseHeader;
    text += '\n';
    for (int i = 0; i < b.count; ++i) {
        appendNumber(text, b.s[i]);
        if (frame == OutputFrame::World) {
            const Pose X_WJ = worldPose(robot, b, i);
            appendPose(text, X_WJ.p, X_WJ.R);
        } else {
            appendPose(text, b.p_B[i], b.R_B[i]);
        }
        text += '\n';
    }
    return text;
}

void appendNumber(std::string& out, double v) {
    char buf[32];
    const auto result = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, result.ptr);
}

std::string mainUsage() {
    return "Usage: ctrsense-cli <command> [options]\n"
           "\n"
           "Shape estimation for concentric tube continuum robots from the base wrench.\n"
           "\n"
           "Commands:\n"
           "  estimate        estimate the backbone from one wrench, or tip poses from a stream\n"
           "  simulate        the Cosserat model's shape and base wrench for known loads\n"
           "  accuracy-study  Algorithm 1 against the Cosserat model over n = 5..200 links\n"
           "  record          record a session from a rig while estimating\n"
           "  sweep           move a drive through a plan, settle, average, record each hold\n"
           "  crop            a time range of a session as a new session\n"
           "  import          tracked markers (Motive or plain CSV) as a session's markers.csv\n"
           "  register        the tracker frame's registration into W, saved in the session\n"
           "  evaluate        a session's estimate against its markers (the paper's Table 5)\n"
           "  reestimate      a session re-estimated with other settings, on every core\n"
           "  export-backbone the backbone of every sample of a session's range as CSV\n"
           "  study table5    the paper's Table 5 on the simulated rig, beside the printed one\n"
           "  screenshot      the 3D view of an estimate as a PNG (needs OpenGL: xvfb-run)\n"
           "  plot            a session's wrench plots over a range as PNG or SVG\n"
           "  video           a session's replay as a video: 3D view and plots (needs OpenGL)\n"
           "  report          a session's PDF report: robot, settings, views, plots, errors\n"
           "  devices         the device plugins found: kind, API version, hardware present\n"
           "  stream          run a rig's devices for a while: rate, loss, last sample\n"
           "  drive           move a drive (home, move, jog) and wait until it is there\n"
           "\n"
           "Options:\n"
           "  -h, --help   show this help ('ctrsense-cli estimate --help' for the command)\n"
           "  --version    show the version\n"
           "\n"
           "Exit codes: 0 ok, 1 runtime error (files, data), 2 usage error.\n";
}

std::string estimateUsage() {
    return "Usage:\n"
           "  ctrsense-cli estimate --robot FILE --config a1,b1,...,aN,bN\n"
           "                        --wrench fx,fy,fz,mx,my,mz [options] [--out FILE]\n"
           "  ctrsense-cli estimate --robot FILE --wrench-csv W.csv --config-csv C.csv\n"
           "                        [--filter order,cutoff_hz] [options] --out tips.csv\n"
           "\n"
           "One estimate writes the shape CSV (s,x,y,z,r11..r33, one row per joint, SI) to\n"
           "stdout or --out; an estimate outside the model's validity (a tube's strain past\n"
           "its max_strain, a link turning past the scheme's bound) is an error (exit 1).\n"
           "A stream writes tips.csv (t,x,y,z,r11..r33,status, one row per wrench sample;\n"
           "no pose unless the status is ok) and prints the count of samples per status\n"
           "that is not ok and the samples/s (the whole run, reading and writing included).\n"
           "Before the filter every sample passes a gate: non_finite, saturated (past\n"
           "--full-scale) and outlier (past 10 x 1.4826 x the running median absolute\n"
           "deviation + 1 N or 0.1 N·m, over the last 128 samples) are counted, not\n"
           "estimated, and the filter holds the last good sample in their place.\n"
           "Statuses: ok non_finite invalid_configuration outlier saturated beyond_strain\n"
           "beyond_link_bound not_converged unresolved near_singular non_finite_result.\n"
           "\n"
           "Inputs:\n"
           "  --robot FILE          robot description (JSON)\n"
           "  --config LIST         alpha_i,beta_i per tube, innermost (tube 1) first;\n"
           "                        alpha in rad or with 'deg'/'rad', beta in m or 'mm'/'m'\n"
           "  --wrench LIST         fx,fy,fz in N, mx,my,mz in N·m ('N', 'Nm', 'Nmm' accepted)\n"
           "  --wrench-csv FILE     stream, header t,fx,fy,fz,mx,my,mz (t strictly increasing)\n"
           "  --config-csv FILE     stream, header t,alpha_1,beta_1,...,alpha_N,beta_N; each\n"
           "                        sample uses the last row with t_config <= t (the first row\n"
           "                        before that)\n"
           "  --filter ORDER,HZ     Butterworth low-pass (causal) on the wrench stream; the\n"
           "                        sample rate is 1 / median step of the first 8192 rows' t\n"
           "  --full-scale F,M      the sensor's range per axis (N, N·m; e.g. 40,2): samples\n"
           "                        at or past it are 'saturated' (default: unknown)\n"
           "  --sample-rate HZ      the stream's nominal rate, for the filter (default: the\n"
           "                        measured one); it must agree with the median step\n"
           "                        within 1 %, else the cutoff would be wrong: an error\n"
           "  --threads N           threads for a stream, 0 = all cores (default); the\n"
           "                        output is the same for any N (chunks of 8192 rows are\n"
           "                        parsed, estimated and written in parallel, filtered in\n"
           "                        order; the Cosserat model starts cold at each chunk)\n"
           "\n"
           "Options:\n"
           "  --links N             links per segment, 1..100000 (default 50)\n"
           "  --model M             algorithm1 (the paper's, default) or cosserat (the\n"
           "                        Rucker model's inverse problem: slower, exact within the\n"
           "                        model; its shape CSV is the centreline every 1 mm)\n"
           "  --scheme S            paper, midpoint or midpoint2 (default midpoint2)\n"
           "  --no-gravity          ignore the tubes' weight (default: the robot's gravity)\n"
           "  --frame F             output in base or world frame (default base)\n"
           "  --wrench-frame F      the wrench is in the base frame, or a raw sensor reading\n"
           "                        to calibrate with the robot's sensor block (default base)\n"
           "  --out FILE            write the CSV to FILE\n"
           "  -h, --help            show this help\n"
           "\n"
           "Values may start with '-': '--config -0.5,-0.01' and '--config=-0.5,-0.01' both\n"
           "work. Exit codes: 0 ok, 1 runtime error (files, data), 2 usage error.\n";
}

int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err) noexcept {
    try {
        std::vector<std::string> args;
        for (int i = 1; i < argc; ++i) args.emplace_back(argv[i] ? argv[i] : "");
        const int code = dispatch(args, out, err);
        // Output to standard output (help, shapes, summaries) may fail only when flushed: a
        // full disk or a closed pipe. Then the run failed, whatever it computed.
        errno = 0;
        out.flush();
        if (!out) {
            const int error = errno;
            report(err, ("cannot write to standard output" +
                         (error ? ": " + std::generic_category().message(error) : std::string()))
                            .c_str());
            return kExitRuntime;
        }
        return code;
    } catch (const UsageError& e) {
        report(err, e.what());
        return kExitUsage;
    } catch (const std::exception& e) {
        report(err, e.what());
        return kExitRuntime;
    } catch (...) {
        report(err, "unknown error");
        return kExitRuntime;
    }
}

}  // namespace ctr::cli
