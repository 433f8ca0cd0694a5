// Speed of the input parsers on hostile input (issue 8). The duplicate checks of the robot
// JSON's keys and of a CSV header were O(n^2): 200k keys took 34 s, 200k columns 36 s. Both are
// now O(n log n); targets: 200k keys or columns well under a second. CsvReader streams a wrench
// CSV in bounded memory: items_per_second is rows per second, maxRss_MB the process's peak
// resident memory after the run (the CLI's target: under 100 MB for 10 M rows).
// Run: build/hA/bench/bench_parsers (the 10 M-row case writes a 690 MB file to the temporary
// directory, removed at exit; --benchmark_filter='-/10000000' leaves it out). For the reader's
// memory alone run it by itself: --benchmark_filter=CsvReader (the JSON cases' peak is higher).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

#include "ctr/csv.h"
#include "ctr/robot.h"

namespace {

using namespace ctr;

/// The paper's two-tube robot with `keys` extra members "k0".."k<keys-1>" in its first tube,
/// and, if `duplicate`, "k0" once more at the end of that tube.
std::string robotWithKeys(int keys, bool duplicate) {
    std::string extra;
    for (int i = 0; i < keys; ++i) extra += "\"k" + std::to_string(i) + "\": 0, ";
    if (duplicate) extra += "\"k0\": 1, ";
    return R"({"name": "keys", "tubes": [{"name": "inner rod", )" + extra +
           R"("outer_diameter": 0.0028, "inner_diameter": 0.0, "straight_length": 0.1788,
             "curved_length": 0.150, "curvature": 10.47, "youngs_modulus": 1.7e9,
             "poisson_ratio": 0.35, "density": 1140}]})";
}

std::string headerWithColumns(int columns, bool duplicate) {
    std::string header;
    for (int i = 0; i < columns; ++i) header += (i ? ",c" : "c") + std::to_string(i);
    if (duplicate) header += ",c0";
    return header + "\n";
}

void robotKeys(benchmark::State& state, bool duplicate) {
    const std::string text = robotWithKeys(static_cast<int>(state.range(0)), duplicate);
    const std::string expected = duplicate ? "duplicate field" : "unknown field";
    for (auto _ : state) {
        try {
            parseRobotJson(text, "keys.json");
            state.SkipWithError("loaded");
        } catch (const RobotError& e) {
            if (e.reason().compare(0, expected.size(), expected) != 0) {
                state.SkipWithError(e.what());
            }
        }
    }
    state.SetItemsProcessed(state.iterations() * state.range(0));
    state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}

void BM_RobotJsonUnknownKeys(benchmark::State& state) {
    robotKeys(state, false);
}
void BM_RobotJsonDuplicateKey(benchmark::State& state) {
    robotKeys(state, true);
}
BENCHMARK(BM_RobotJsonUnknownKeys)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RobotJsonDuplicateKey)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);

void csvHeader(benchmark::State& state, bool duplicate) {
    const std::string text = headerWithColumns(static_cast<int>(state.range(0)), duplicate);
    for (auto _ : state) {
        try {
            const CsvTable table = parseCsv(text, "header.csv");
            if (duplicate || table.header.size() != static_cast<std::size_t>(state.range(0))) {
                state.SkipWithError("wrong header");
            }
            benchmark::DoNotOptimize(table.header.data());
        } catch (const CsvError& e) {
            if (!duplicate) state.SkipWithError(e.what());
        }
    }
    state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_CsvHeader(benchmark::State& state) {
    csvHeader(state, false);
}
void BM_CsvHeaderDuplicate(benchmark::State& state) {
    csvHeader(state, true);
}
BENCHMARK(BM_CsvHeader)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CsvHeaderDuplicate)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);

/// The files wrenchFile wrote, removed when the process ends.
struct TemporaryFiles {
    std::vector<std::filesystem::path> paths;
    ~TemporaryFiles() {
        std::error_code ignored;
        for (const auto& p : paths) std::filesystem::remove(p, ignored);
    }
};

/// A wrench stream of `rows` rows in the temporary directory, written once per size and run.
std::string wrenchFile(std::int64_t rows) {
    static TemporaryFiles files;
    const auto path = std::filesystem::temp_directory_path() /
                      ("ctrsense-bench-wrench-" + std::to_string(::getpid()) + "-" +
                       std::to_string(rows) + ".csv");
    if (std::filesystem::exists(path)) return path.string();
    files.paths.push_back(path);
    std::FILE* f = std::fopen(path.string().c_str(), "wb");
    if (!f) throw std::runtime_error("cannot write " + path.string());
    std::fputs("t,fx,fy,fz,mx,my,mz\n", f);
    for (std::int64_t i = 0; i < rows; ++i) {
        std::fprintf(f, "%.4f,%.6f,%.6f,%.6f,%.7f,%.7f,%.7f\n", static_cast<double>(i) * 1e-3,
                     0.01 * static_cast<double>(i % 101), -0.02, 0.125,
                     1e-4 * static_cast<double>(i % 7), 0.0, -3.5e-3);
    }
    if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path.string());
    return path.string();
}

double maxRssMb() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

void BM_CsvReaderRows(benchmark::State& state) {
    const std::string path = wrenchFile(state.range(0));
    double sum = 0;
    for (auto _ : state) {
        CsvReader reader(path);
        std::vector<double> row;
        std::int64_t rows = 0;
        while (reader.next(row)) {
            sum += row[1];
            ++rows;
        }
        if (rows != state.range(0)) state.SkipWithError("wrong row count");
    }
    benchmark::DoNotOptimize(sum);
    state.SetItemsProcessed(state.iterations() * state.range(0));
    state.SetBytesProcessed(state.iterations() *
                            static_cast<std::int64_t>(std::filesystem::file_size(path)));
    state.counters["maxRss_MB"] = maxRssMb();
}
BENCHMARK(BM_CsvReaderRows)->Arg(1000000)->Arg(10000000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
