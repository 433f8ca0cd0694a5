// Issue 8, "Streams are streamed": `ctrsense-cli estimate --wrench-csv` over long streams, run as
// a child process; reports its wall time, samples/s and peak resident memory (ru_maxrss of the
// child), which must stay bounded (< 100 MB) whatever the length. The input is generated once
// per row count into $TMPDIR (about 60 bytes a row: 10 M rows are 0.6 GB).
// Run: build/release/bench/bench_cli_stream --benchmark_filter='rows:1000000/'
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <spawn.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;

namespace {

std::string tempDir() {
    const char* t = std::getenv("TMPDIR");
    return t && *t ? t : "/tmp";
}

/// Writes the wrench and configuration files for `rows` samples at 8 kHz, unless present.
void makeInput(long rows, const std::string& wrench, const std::string& config) {
    if (std::FILE* f = std::fopen(wrench.c_str(), "rb")) {
        std::fclose(f);
        return;
    }
    std::FILE* w = std::fopen(wrench.c_str(), "wb");
    std::fputs("t,fx,fy,fz,mx,my,mz\n", w);
    for (long i = 0; i < rows; ++i) {
        const double t = static_cast<double>(i) / 8000.0;
        const double fx = 0.01 * static_cast<double>((i % 97) - 48) / 48.0;
        const double my = 0.003 + 1e-5 * static_cast<double>(i % 13);
        std::fprintf(w, "%.9g,%.6g,0.002,-0.245,0.001,%.6g,0\n", t, fx, my);
    }
    std::fclose(w);
    std::FILE* c = std::fopen(config.c_str(), "wb");
    std::fputs("t,alpha_1,beta_1,alpha_2,beta_2\n0,0,0,1,0\n", c);
    std::fclose(c);
}

void BM_CliStream(benchmark::State& state) {
    const long rows = state.range(0);
    const long threads = state.range(1);  // --threads: 0 = all cores
    const std::string dir = tempDir();
    const std::string wrench = dir + "/ctrsense-bench-w-" + std::to_string(rows) + ".csv";
    const std::string config = dir + "/ctrsense-bench-c.csv";
    const std::string out = dir + "/ctrsense-bench-tips.csv";
    makeInput(rows, wrench, config);
    const std::string robot = CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json";
    std::vector<std::string> args = {CTRSENSE_CLI, "estimate",    "--robot",  robot,
                                     "--wrench-csv", wrench,      "--config-csv", config,
                                     "--filter",     "5,30",      "--scheme", "midpoint",
                                     "--threads",    std::to_string(threads),
                                     "--out",        out};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    double peakMb = 0, seconds = 0;
    for (auto _ : state) {
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
        pid_t pid = 0;
        const auto t0 = std::chrono::steady_clock::now();
        if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) {
            state.SkipWithError("cannot start ctrsense-cli");
            return;
        }
        int status = 0;
        rusage usage{};
        wait4(pid, &status, 0, &usage);
        seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        posix_spawn_file_actions_destroy(&actions);
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            state.SkipWithError("ctrsense-cli failed");
            return;
        }
        peakMb = static_cast<double>(usage.ru_maxrss) / 1024.0;  // kB on Linux
        state.SetIterationTime(seconds);
    }
    state.counters["peak_rss_MB"] = peakMb;
    state.counters["samples_per_s"] = static_cast<double>(rows) / seconds;  // whole process
    std::remove(out.c_str());
}
// Issue 9's target: the midpoint scheme, 50 links, a 1,000,000-row stream at >= 120,000
// samples/s on one core (threads 1) and >= 1.7x that on two (threads 2), whole process.
BENCHMARK(BM_CliStream)
    ->ArgNames({"rows", "threads"})
    ->Args({100000, 1})
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Args({1000000, 0})
    ->Args({10000000, 0})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
