// Issue 12, plot export (ui/export/plot_export.h): drawing cost bounded by the output's pixel
// columns, not by the data. An hour at 8 kHz (28.8 M samples, generated in memory):
//  - BM_FoldHour: folding it into the min/max columns of a 1600x900 figure (per-sample cost,
//    the part that grows with the data: samples/s);
//  - BM_RenderPng / BM_RenderSvg: painting the folded hour (what grows with the pixels only),
//    with the SVG's size in bytes as a counter.
// The offscreen platform (no display needed).
#include <benchmark/benchmark.h>

#include <QGuiApplication>
#include <QImage>
#include <cmath>
#include <numbers>

#include "export/plot_export.h"

using namespace ctr;
using namespace ctr::ui;

namespace {

constexpr double kRate = 8000;
constexpr double kSeconds = 3600;

WrenchFigure hourFigure(std::size_t* samples = nullptr) {
    WrenchFigure f = makeWrenchFigure(QSize(1600, 900), {}, 0.0, kSeconds, MomentUnit::NewtonMillimetre);
    const auto n = static_cast<std::int64_t>(kSeconds * kRate);
    float v[kWrenchStoredChannels];
    for (std::int64_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) / kRate;
        const float s = static_cast<float>(std::sin(2 * std::numbers::pi * 0.01 * t));
        for (int c = 0; c < kWrenchStoredChannels; ++c) v[c] = s * static_cast<float>(1 + c % 6) + 0.01f * static_cast<float>(i % 7);
        f.add(t, v, 1);
    }
    fitWrenchFigure(f);
    if (samples) *samples = f.samples;
    return f;
}

void BM_FoldHour(benchmark::State& state) {
    std::size_t samples = 0;
    for (auto _ : state) benchmark::DoNotOptimize(hourFigure(&samples));
    state.counters["samples"] = static_cast<double>(samples);
    state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FoldHour)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_RenderPng(benchmark::State& state) {
    const WrenchFigure f = hourFigure();
    for (auto _ : state) benchmark::DoNotOptimize(renderWrenchFigure(f));
}
BENCHMARK(BM_RenderPng)->Unit(benchmark::kMillisecond);

void BM_RenderSvg(benchmark::State& state) {
    const WrenchFigure f = hourFigure();
    qsizetype bytes = 0;
    for (auto _ : state) bytes = wrenchFigureSvg(f).size();
    state.counters["svg_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_RenderSvg)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
    QGuiApplication app(argc, argv);
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
