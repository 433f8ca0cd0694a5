// Issue 11's scale targets on a generated 1-hour session at 8 kHz (28.8 M wrench rows):
//  - BM_OpenSession: open it with its index, draw the whole-session overview (per-pixel min/max
//    of fz over 1920 columns, from the index alone) and read the first frame's block:
//    target < 2 s and < 300 MB added to the resident memory;
//  - BM_Seek: a seek to a random time: one block read (target: within one display frame);
//  - BM_Reestimate/threads: the re-estimation engine (ctr/reestimate.h; Algorithm 1, midpoint2,
//    50 links, the 5th-order 30 Hz filter: the session's settings) over the session's first
//    kReestimateSeconds (3 M samples), written as an estimate set: samples/s on 1 and 2
//    threads (targets >= 80,000 per core and >= 1.7x that on two), with the load average.
//  - BM_OpenMarkers/1 and /0: a generated session whose markers.csv holds 1 h of 15 markers at
//    240 Hz (13 M rows, about 600 MB; written by SessionWriter, so with its index): open the
//    session (index and first block), then one seek (one block of frames); the resident memory
//    added by each and the time to open with the index (/1) and without it (/0: the index
//    rebuilt in memory, the whole file scanned, nothing kept but the index);
//  - BM_MarkersReadWhole: readMarkerCsv of the same file, the former way (for comparison).
// The session is generated once into $CTRSENSE_BENCH_DATA (default: bench-data/ beside this
// binary) and kept for later runs; the benchmark skips when the disk has less than 5 GB free.
// `--cold` (root only) drops the page cache before each open, so that the open reads the disk.
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "ctr/markers.h"
#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "test_robots.h"

namespace fs = std::filesystem;
using namespace ctr;
using namespace ctr::session;

namespace {

constexpr std::int64_t kRows = 3600LL * 8000;
bool g_cold = false;

std::string dataDir() {
    if (const char* d = std::getenv("CTRSENSE_BENCH_DATA"); d && *d) return d;
    return (fs::path(CTRSENSE_BENCH_BINARY_DIR) / "bench-data").string();
}

double rssMb() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
    return 0;
}

double freeGb(const std::string& dir) {
    struct statvfs s {};
    if (statvfs(dir.c_str(), &s) != 0) return 0;
    return static_cast<double>(s.f_bavail) * static_cast<double>(s.f_frsize) / 1e9;
}

/// The session's folder, generated if missing (empty string: not enough disk).
std::string session1h(std::string* why) {
    const std::string base = dataDir();
    const std::string dir = base + "/session-1h-8khz";
    // v2: with a config.csv row at t = 0 (re-estimation needs the configuration); a session
    // generated before it is generated again.
    const std::string done = dir + "/.complete-v2";
    if (fs::exists(done)) return dir;
    fs::create_directories(base);
    if (freeGb(base) < 5.0) {
        *why = "needs 5 GB free in " + base;
        return {};
    }
    fs::remove_all(dir);
    SessionInfo info;
    info.startUtc = utcNow();
    info.startSteadyNs = 0;
    info.robot = test::paperTwoTubeRobot();
    info.estimator.sampleRateHz = 8000;
    const auto t0 = std::chrono::steady_clock::now();
    {
        SessionWriter w(dir, info, {});
        Configuration q = Configuration::home(2);
        q.alpha[0] = q.alpha[1] = 0.3;
        w.appendConfiguration(0, 0, q, nullptr);
        std::mt19937_64 rng(1);
        std::normal_distribution<double> noise(0.0, 0.01);
        WrenchSample s;
        for (std::int64_t i = 0; i < kRows; ++i) {
            const double t = static_cast<double>(i) / 8000.0;
            s.sequence = i;
            s.t = t;
            s.hostNs = i * 125'000;
            s.raw_S.force = Vec3(0.05 * std::sin(0.1 * t) + noise(rng), noise(rng), -0.2 + noise(rng));
            s.raw_S.moment = Vec3(1e-3 * noise(rng), 1e-3 * noise(rng), 1e-4 * noise(rng));
            if (!w.appendWrench(s)) {
                *why = w.error();
                return {};
            }
            if (i % 80000 == 0) w.pump(s.hostNs);
        }
        w.close();
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "generated %s: %lld rows, %.1f GB, in %.0f s\n", dir.c_str(),
                 static_cast<long long>(kRows), static_cast<double>(fs::file_size(dir + "/wrench.csv")) / 1e9, secs);
    std::ofstream(done) << "ok\n";
    return dir;
}

constexpr std::int64_t kMarkerFrames = 3600LL * 240;
constexpr int kMarkerCount = 15;

/// A session with 1 h of markers (15 at 240 Hz) and a few wrench rows, generated if missing.
std::string markers1h(std::string* why) {
    const std::string base = dataDir();
    const std::string dir = base + "/session-1h-markers-240hz";
    const std::string done = dir + "/.complete-v1";
    if (fs::exists(done)) return dir;
    fs::create_directories(base);
    if (freeGb(base) < 5.0) {
        *why = "needs 5 GB free in " + base;
        return {};
    }
    fs::remove_all(dir);
    SessionInfo info;
    info.startUtc = utcNow();
    info.startSteadyNs = 0;
    info.robot = test::paperTwoTubeRobot();
    info.correspondence = defaultCorrespondence(kMarkerCount, 0.005);
    const auto t0 = std::chrono::steady_clock::now();
    {
        SessionWriter w(dir, info, {});
        WrenchSample s;
        for (std::int64_t i = 0; i < 10; ++i) {
            s.sequence = i;
            s.hostNs = i * 125'000;
            w.appendWrench(s);
        }
        std::mt19937_64 rng(2);
        std::normal_distribution<double> noise(0.0, 0.000235);
        MarkerFrame f;
        f.count = kMarkerCount;
        for (std::int64_t i = 0; i < kMarkerFrames; ++i) {
            f.hostNs = i * 1'000'000'000LL / 240;
            const double t = static_cast<double>(i) / 240.0;
            for (int k = 0; k < kMarkerCount; ++k)
                f.p_W[static_cast<std::size_t>(k)] =
                    (i + k) % 500 == 0 ? Vec3(Vec3::Constant(std::nan("")))  // an occlusion now and then
                                       : Vec3(0.01 * std::sin(0.1 * t) + noise(rng), noise(rng), 0.1 - 0.005 * k + noise(rng));
            if (!w.appendMarkers(f)) {
                *why = w.error();
                return {};
            }
            if (i % 24000 == 0) w.pump(f.hostNs);
        }
        w.close();
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "generated %s: %lld marker rows, %.2f GB, in %.0f s\n", dir.c_str(),
                 static_cast<long long>(kMarkerFrames * kMarkerCount),
                 static_cast<double>(fs::file_size(dir + "/markers.csv")) / 1e9, secs);
    std::ofstream(done) << "ok\n";
    return dir;
}

void dropCaches() {
    ::sync();
    std::ofstream f("/proc/sys/vm/drop_caches");
    f << "3\n";
}

void BM_OpenSession(benchmark::State& state) {
    std::string why;
    const std::string dir = session1h(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    double worstS = 0, worstMb = 0;
    for (auto _ : state) {
        state.PauseTiming();
        if (g_cold) dropCaches();
        const double before = rssMb();
        state.ResumeTiming();
        const auto t0 = std::chrono::steady_clock::now();
        Session s(dir);
        if (!s.indexesComplete()) state.SkipWithError("the index does not cover the session");
        const StreamReader& w = s.wrench();
        // The overview: 1920 columns of fz's min/max, from the index alone.
        const std::vector<OverviewBin> lo = overview(w, static_cast<std::size_t>(w.column("fz")), 1920);
        // The first frame: the first block's rows.
        std::vector<double> rows;
        w.readBlock(0, rows);
        benchmark::DoNotOptimize(lo.data());
        benchmark::DoNotOptimize(rows.data());
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        worstS = std::max(worstS, secs);
        worstMb = std::max(worstMb, rssMb() - before);
        state.counters["blocks"] = static_cast<double>(w.blockCount());
        state.counters["rows"] = static_cast<double>(w.rowCount());
    }
    state.counters["open_overview_first_frame_s_max"] = worstS;
    state.counters["rss_added_mb_max"] = worstMb;
    state.counters["cold_cache"] = g_cold ? 1 : 0;
}
BENCHMARK(BM_OpenSession)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_Seek(benchmark::State& state) {
    std::string why;
    const std::string dir = session1h(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    Session s(dir);
    const StreamReader& w = s.wrench();
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> at(w.firstT(), w.lastT());
    std::vector<double> rows;
    rows.reserve(1000 * w.columns());
    for (auto _ : state) {
        rows.clear();
        w.readBlock(w.blockAt(at(rng)), rows);
        benchmark::DoNotOptimize(rows.data());
    }
    state.counters["block_rows"] = static_cast<double>(rows.size() / w.columns());
}
BENCHMARK(BM_Seek)->Unit(benchmark::kMicrosecond);

void BM_OpenMarkers(benchmark::State& state) {
    std::string why;
    const std::string dir = markers1h(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    const bool indexed = state.range(0) != 0;
    const std::string index = dir + "/markers.csv.index", aside = index + ".aside";
    double worstOpenS = 0, worstOpenMb = 0, worstSeekMb = 0;
    std::mt19937_64 rng(4);
    for (auto _ : state) {
        state.PauseTiming();
        if (!indexed) fs::rename(index, aside);
        if (g_cold) dropCaches();
        const double before = rssMb();
        state.ResumeTiming();
        const auto t0 = std::chrono::steady_clock::now();
        {
            Session s(dir);
            MarkerStream* m = s.markers();
            if (!m) {
                state.SkipWithError("no markers.csv");
                break;
            }
            if (!m->rows().indexComplete()) s.buildIndexes({}, false);  // the background build
            const MarkerSeries first = m->readFrames(0);
            benchmark::DoNotOptimize(first.p.data());
            const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double opened = rssMb();
            worstOpenS = std::max(worstOpenS, secs);
            worstOpenMb = std::max(worstOpenMb, opened - before);
            // One seek: the block of a random time.
            std::uniform_real_distribution<double> at(m->rows().firstT(), m->rows().lastT());
            const MarkerSeries block = m->readFrames(m->rows().blockAt(at(rng)));
            benchmark::DoNotOptimize(block.p.data());
            worstSeekMb = std::max(worstSeekMb, rssMb() - opened);
            state.counters["blocks"] = static_cast<double>(m->rows().blockCount());
            state.counters["rows"] = static_cast<double>(m->rows().rowCount());
            state.counters["block_frames"] = static_cast<double>(block.frames());
        }
        state.PauseTiming();
        if (!indexed) fs::rename(aside, index);
        state.ResumeTiming();
    }
    state.counters["open_first_block_s_max"] = worstOpenS;
    state.counters["rss_added_open_mb_max"] = worstOpenMb;
    state.counters["rss_added_seek_mb_max"] = worstSeekMb;
    state.counters["cold_cache"] = g_cold ? 1 : 0;
}
BENCHMARK(BM_OpenMarkers)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_MarkerSeek(benchmark::State& state) {
    std::string why;
    const std::string dir = markers1h(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    Session s(dir);
    MarkerStream& m = *s.markers();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> at(m.rows().firstT(), m.rows().lastT());
    for (auto _ : state) {
        const MarkerSeries block = m.readFrames(m.rows().blockAt(at(rng)));
        benchmark::DoNotOptimize(block.p.data());
    }
}
BENCHMARK(BM_MarkerSeek)->Unit(benchmark::kMicrosecond);

void BM_MarkersReadWhole(benchmark::State& state) {
    std::string why;
    const std::string dir = markers1h(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    double mb = 0;
    for (auto _ : state) {
        const double before = rssMb();
        MarkerReadOptions o;
        o.tolerant = true;
        const MarkerSeries all = readMarkerCsv(dir + "/markers.csv", o);
        benchmark::DoNotOptimize(all.p.data());
        mb = rssMb() - before;
        state.counters["frames"] = static_cast<double>(all.frames());
    }
    state.counters["rss_added_mb"] = mb;
}
BENCHMARK(BM_MarkersReadWhole)->Unit(benchmark::kSecond)->Iterations(1);

constexpr double kReestimateSeconds = 375;  // 3 M samples at 8 kHz

std::string loadAverage() {
    std::ifstream in("/proc/loadavg");
    std::string a, b, c;
    in >> a >> b >> c;
    return a + " " + b + " " + c;
}

void BM_Reestimate(benchmark::State& state) {
    std::string why;
    const std::string dir = session1h(&why);
    if (dir.empty()) {
        state.SkipWithError(why.c_str());
        return;
    }
    Session s(dir);
    ReestimateSettings settings = settingsOf(s);
    settings.fromT = 0;
    settings.toT = kReestimateSeconds - 1e-9;
    settings.threads = static_cast<int>(state.range(0));
    const std::string out = dataDir() + "/reestimate-bench.csv";
    ReestimateSummary r;
    const std::string loadBefore = loadAverage();
    // The process's CPU time (every thread's): on a shared machine the wall time says how
    // much of the CPU the run got, this says what the run costs.
    const auto cpuSeconds = [] {
        rusage u{};
        getrusage(RUSAGE_SELF, &u);
        return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
               1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
    };
    double cpu = 0;
    for (auto _ : state) {
        const double c0 = cpuSeconds();
        r = writeEstimates(s, settings, out);
        cpu = cpuSeconds() - c0;
        state.SetIterationTime(r.seconds);
    }
    std::fprintf(stderr,
                 "reestimate threads=%d: %zu samples in %.2f s wall = %.0f samples/s (%.0f per thread); CPU %.2f s = %.0f "
                 "samples per CPU-second; ok %lld; load average %s -> %s\n",
                 r.threads, r.samples, r.seconds, static_cast<double>(r.samples) / r.seconds,
                 static_cast<double>(r.samples) / r.seconds / r.threads, cpu, static_cast<double>(r.samples) / cpu,
                 static_cast<long long>(r.counts[EstimateStatus::Ok]), loadBefore.c_str(), loadAverage().c_str());
    state.counters["cpu_s"] = cpu;
    state.counters["samples_per_cpu_s"] = static_cast<double>(r.samples) / cpu;
    state.counters["samples"] = static_cast<double>(r.samples);
    state.counters["samples_per_s"] = static_cast<double>(r.samples) / r.seconds;
    state.counters["samples_per_s_per_thread"] = static_cast<double>(r.samples) / r.seconds / r.threads;
    std::error_code ec;
    fs::remove(out, ec);
    fs::remove(out + ".index", ec);
}
BENCHMARK(BM_Reestimate)->Arg(1)->Arg(2)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);

}  // namespace

int main(int argc, char** argv) {
    for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--cold") {
            g_cold = ::geteuid() == 0;
            for (int k = i; k + 1 < argc; ++k) argv[k] = argv[k + 1];
            --argc;
            break;
        }
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
