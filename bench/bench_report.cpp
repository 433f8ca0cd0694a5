// Issue 12's report target: the PDF report (ui/export/report.h) of a 10-minute session in
// < 10 s. The session is generated once with core's SessionWriter into $CTRSENSE_BENCH_DATA
// (default: bench-data/ beside this binary): 10 min of wrench at 8 kHz (4.8 M rows, about
// 300 MB of CSV, values in a sensor's steps), a new configuration every 10 s, 15 markers in W at 100 Hz (60,000 frames,
// 1 mm off the unloaded shape). The injected painters are cheap (a filled image, a rectangle):
// the 3D renderer and the wrench plots are measured by their own benchmarks.
// Counters: the whole report (s), its parts' wall and CPU times (hashing, run on a second
// thread beside the evaluation; the evaluation; the painting), the pages, the frames and the
// wrench CSV's size; idle_estimate_s is the report's time on two idle cores from the CPU times
// (max(hash, evaluation) + paint), for a shared, loaded machine.
#include <benchmark/benchmark.h>

#include <QGuiApplication>
#include <QPainter>
#include <sys/statvfs.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "ctr/estimator.h"
#include "ctr/session.h"
#include "export/report.h"
#include "test_robots.h"

namespace fs = std::filesystem;
using namespace ctr;
using namespace ctr::session;

namespace {

constexpr std::int64_t kRows = 600LL * 8000;
constexpr int kConfigEvery = 80000;  // 10 s
constexpr int kMarkerEvery = 80;     // 100 Hz

std::string dataDir() {
    if (const char* d = std::getenv("CTRSENSE_BENCH_DATA"); d && *d) return d;
    return (fs::path(CTRSENSE_BENCH_BINARY_DIR) / "bench-data").string();
}

double freeGb(const std::string& dir) {
    struct statvfs s {};
    if (statvfs(dir.c_str(), &s) != 0) return 0;
    return static_cast<double>(s.f_bavail) * static_cast<double>(s.f_frsize) / 1e9;
}

Configuration configNumber(int k) {
    Configuration q = Configuration::home(2);
    q.alpha[0] = 0.4 * std::sin(0.7 * k);
    q.alpha[1] = 0.5 * std::cos(0.3 * k);
    q.beta[0] = -0.012 - 0.001 * (k % 5);
    q.beta[1] = q.beta[0] + 0.0005;
    return q;
}

Vec3 quantise(const Vec3& v, double step) {
    return Vec3(std::round(v.x() / step) * step, std::round(v.y() / step) * step, std::round(v.z() / step) * step);
}

/// The session's folder, generated if missing (empty: not enough disk, `why` says so).
std::string session10min(std::string* why) {
    const std::string base = dataDir();
    const std::string dir = base + "/session-10min-8khz-markers";
    const std::string done = dir + "/.complete-v2";  // v2: quantised values (about 300 MB)
    if (fs::exists(done)) return dir;
    fs::create_directories(base);
    if (freeGb(base) < 1.0) {
        *why = "needs 1 GB free in " + base;
        return {};
    }
    fs::remove_all(dir);
    SessionInfo info;
    info.ctrsenseVersion = "bench";
    info.startUtc = utcNow();
    info.notes = "bench_report: 10 min at 8 kHz, 15 markers at 100 Hz";
    info.robot = test::paperTwoTubeRobot();
    info.estimator.sampleRateHz = 8000;
    info.correspondence = defaultCorrespondence();
    const auto t0 = std::chrono::steady_clock::now();
    {
        SessionWriter w(dir, info, {});
        std::vector<std::string> names;
        for (const auto& m : info.correspondence) names.push_back(m.name);
        const MarkerMatch match = matchMarkers(names, info.correspondence);
        EstimatorOptions unloaded;
        unloaded.gravity = false;
        EstimatorWorkspace ws(info.robot, unloaded);
        std::vector<Vec3> p_W;
        std::mt19937_64 rng(1);
        std::normal_distribution<double> noise(0.0, 0.01);
        WrenchSample s;
        for (std::int64_t i = 0; i < kRows; ++i) {
            const std::int64_t ns = i * 125'000;
            if (i % kConfigEvery == 0) {
                const Configuration q = configNumber(static_cast<int>(i / kConfigEvery));
                w.appendConfiguration(ns, i / kConfigEvery, q, nullptr);
                if (!estimate(info.robot, q, Wrench{}, ws).ok()) {
                    *why = "the unloaded shape of configuration " + std::to_string(i / kConfigEvery) + " failed";
                    return {};
                }
                p_W = predictMarkers_W(info.robot.X_WB, ws.backbone, info.correspondence, match);
            }
            s.sequence = i;
            s.t = static_cast<double>(i) / 8000.0;
            s.hostNs = ns;
            // A sensor's counts: 0.1 mN and 1 uN·m steps (a Nano17's are coarser), so the CSV
            // holds what a recording holds, not 17 random digits a cell.
            s.raw_S.force = quantise(Vec3(0.05 * std::sin(0.1 * s.t) + noise(rng), noise(rng), -0.2 + noise(rng)), 1e-4);
            s.raw_S.moment = quantise(Vec3(1e-3 * noise(rng), 1e-3 * noise(rng), 1e-4 * noise(rng)), 1e-6);
            if (!w.appendWrench(s)) {
                *why = w.error();
                return {};
            }
            if (i % kMarkerEvery == 0) {
                MarkerFrame f;
                f.sequence = i / kMarkerEvery;
                f.hostNs = ns;
                f.count = 15;
                for (std::size_t k = 0; k < 15; ++k) f.p_W[k] = quantise(p_W[k] + Vec3(0, 0, 1e-3), 1e-5);  // 0.01 mm
                w.appendMarkers(f);
            }
            if (i % 80000 == 0) w.pump(ns);
        }
        w.appendEvent(kRows / 2 * 125'000, "note", "bench", "half-way");
        w.close();
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "generated %s: %lld rows, %.0f MB, in %.0f s\n", dir.c_str(), static_cast<long long>(kRows),
                 static_cast<double>(fs::file_size(dir + "/wrench.csv")) / 1e6, secs);
    std::ofstream(done) << "ok\n";
    return dir;
}

void BM_Report(benchmark::State& state) {
    std::string why;
    const std::string dir = session10min(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    ui::ReportRequest r;
    r.sessionDir = QString::fromStdString(dir);
    r.outPath = QString::fromStdString(dataDir() + "/bench_report.pdf");
    r.ctrsenseVersion = "bench";
    r.scene = [](double, ui::ReportCamera, QSize size) {
        QImage img(size, QImage::Format_RGB32);
        img.fill(Qt::darkCyan);
        return img;
    };
    r.wrenchPlots = [](QPainter& p, const QRectF& area, double, double) { p.drawRect(area); };
    ui::ReportSummary sum;
    double hash = 0, eval = 0, paint = 0, hashCpu = 0, evalCpu = 0, paintCpu = 0;
    for (auto _ : state) {
        QString error;
        if (!ui::writeSessionReport(r, {}, &error, &sum)) {
            state.SkipWithError(error.toStdString().c_str());
            return;
        }
        hash += sum.hashSeconds;
        eval += sum.evaluationSeconds;
        paint += sum.paintSeconds;
        hashCpu += sum.hashCpuSeconds;
        evalCpu += sum.evaluationCpuSeconds;
        paintCpu += sum.paintCpuSeconds;
    }
    const auto n = static_cast<double>(state.iterations());
    state.counters["hash_s"] = hash / n;
    state.counters["evaluation_s"] = eval / n;
    state.counters["paint_s"] = paint / n;
    state.counters["hash_cpu_s"] = hashCpu / n;
    state.counters["evaluation_cpu_s"] = evalCpu / n;
    state.counters["paint_cpu_s"] = paintCpu / n;
    // What the report takes on two idle cores: the longer of the two parallel parts, then paint.
    state.counters["idle_estimate_s"] = (std::max(hashCpu, evalCpu) + paintCpu) / n;
    state.counters["pages"] = sum.pages;
    state.counters["frames"] = static_cast<double>(sum.markers.samples);
    state.counters["csv_MB"] = static_cast<double>(fs::file_size(dir + "/wrench.csv")) / 1e6;
}
BENCHMARK(BM_Report)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
    // QPdfWriter lays text out with the platform's fonts: a GUI application, offscreen.
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
    QGuiApplication app(argc, argv);
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
