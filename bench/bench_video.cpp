// Video export speed (issue 12; target: a 1280x720, 30 fps replay in MJPG at >= 2x real time,
// i.e. >= 60 frames of output per second including the 3D view and the plots; >= 1x with
// H.264). The producers here are nearly free (30 pre-painted frames per half, cycled, with a
// moving shape so H.264 cannot skip them), so items_per_second is the engine's own rate:
// composing the halves and the time strip, RGB32 -> BGR, encoding, the read-back check. What it
// leaves of the 1/60 s budget is what the offscreen scene and the plot painter may take.
//   Compose: writeVideo's per-frame work without the encoder (composeVideoFrame + cvtColor).
//   Writer/<fourcc>/<backend>: cv::VideoWriter alone on ready BGR frames.
//   Export/avi, Export/mp4: writeVideo, end to end, 60 frames (2 s of session time) per run.
// Run: build/cc/bench/bench_video (the files go to the temporary folder and are removed).
#include <benchmark/benchmark.h>

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QGuiApplication>
#include <QPainter>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <vector>

#include "export/video_export.h"

namespace {

using namespace ctr::ui;

constexpr int kCycle = 30;

/// 30 frames of `size`: a gradient, a grid and a disc that moves, in `tint`.
std::vector<QImage> paintedFrames(QSize size, QColor tint) {
    std::vector<QImage> frames;
    for (int i = 0; i < kCycle; ++i) {
        QImage img(size, QImage::Format_RGB32);
        QPainter p(&img);
        QLinearGradient g(0, 0, size.width(), size.height());
        g.setColorAt(0, QColor(20, 24, 32));
        g.setColorAt(1, QColor(70, 80, 96));
        p.fillRect(img.rect(), g);
        p.setPen(QColor(110, 110, 120));
        for (int x = 0; x < size.width(); x += 40) p.drawLine(x, 0, x, size.height());
        for (int y = 0; y < size.height(); y += 40) p.drawLine(0, y, size.width(), y);
        p.setRenderHint(QPainter::Antialiasing);
        p.setBrush(tint);
        p.drawEllipse(QPointF(size.width() * (0.2 + 0.6 * i / kCycle), size.height() * 0.5), 60, 60);
        frames.push_back(img);
    }
    return frames;
}

VideoProducers cheapProducers(QSize frame) {
    const VideoLayout l = videoLayout(frame);
    auto scene = std::make_shared<std::vector<QImage>>(paintedFrames(l.scene.size(), QColor(230, 120, 40)));
    auto plots = std::make_shared<std::vector<QImage>>(paintedFrames(l.plots.size(), QColor(40, 160, 230)));
    auto pick = [](std::shared_ptr<std::vector<QImage>> set) {
        return [set](double t, QSize) { return (*set)[static_cast<std::size_t>(t * 30) % kCycle]; };
    };
    return {pick(scene), pick(plots), QStringLiteral("bench")};
}

VideoRequest hd(const QString& path) {
    VideoRequest r;
    r.fromT = 0;
    r.toT = 2.0;  // 60 frames at 30 fps, real time
    r.path = path;
    return r;
}

void Compose(benchmark::State& state) {
    const VideoRequest r = hd(QDir::temp().filePath("bench_video.avi"));
    const VideoProducers p = cheapProducers(r.size);
    cv::Mat bgr;
    int k = 0;
    for (auto _ : state) {
        QString error;
        const QImage frame = composeVideoFrame(r, p, k++ % 60, &error);
        const cv::Mat bgra(frame.height(), frame.width(), CV_8UC4, const_cast<uchar*>(frame.constBits()),
                           static_cast<std::size_t>(frame.bytesPerLine()));
        cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
        benchmark::DoNotOptimize(bgr.data);
    }
    state.SetItemsProcessed(state.iterations());
}

void Writer(benchmark::State& state, const char* fourcc, int api, const char* ext) {
    const VideoRequest r = hd({});
    const VideoProducers p = cheapProducers(r.size);
    std::vector<cv::Mat> frames;
    for (int k = 0; k < kCycle; ++k) {
        QString error;
        const QImage f = composeVideoFrame(r, p, k, &error);
        cv::Mat bgr;
        cv::cvtColor(cv::Mat(f.height(), f.width(), CV_8UC4, const_cast<uchar*>(f.constBits()),
                             static_cast<std::size_t>(f.bytesPerLine())),
                     bgr, cv::COLOR_BGRA2BGR);
        frames.push_back(bgr);
    }
    const std::string path = QFile::encodeName(QDir::temp().filePath(QStringLiteral("bench_video_writer.") + ext)).toStdString();
    cv::VideoWriter w(path, api, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), 30,
                      cv::Size(r.size.width(), r.size.height()));
    if (!w.isOpened()) {
        state.SkipWithError("the writer does not open");
        return;
    }
    std::size_t k = 0;
    for (auto _ : state) w.write(frames[k++ % frames.size()]);
    w.release();
    state.counters["MB_per_frame"] =
        static_cast<double>(QFileInfo(QString::fromStdString(path)).size()) / 1e6 / static_cast<double>(state.iterations());
    QFile::remove(QString::fromStdString(path));
    state.SetItemsProcessed(state.iterations());
}

void Export(benchmark::State& state, const char* ext) {
    const VideoRequest r = hd(QDir::temp().filePath(QStringLiteral("bench_video.") + ext));
    const VideoProducers p = cheapProducers(r.size);
    VideoSummary last;
    for (auto _ : state) {
        QString error;
        const auto s = writeVideo(r, p, {}, &error);
        if (!s) {
            state.SkipWithError(qPrintable(error));
            return;
        }
        last = *s;
    }
    QFile::remove(r.path);
    state.SetItemsProcessed(state.iterations() * last.frames);
    state.counters["x_real_time"] = benchmark::Counter(
        static_cast<double>(state.iterations()) * (r.toT - r.fromT), benchmark::Counter::kIsRate);
    state.SetLabel(qPrintable(last.fourcc + QLatin1Char('/') + last.backend));
}

}  // namespace

BENCHMARK(Compose)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(Writer, MJPG_FFMPEG, "MJPG", cv::CAP_FFMPEG, "avi")->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(Writer, MJPG_CV_MJPEG, "MJPG", cv::CAP_OPENCV_MJPEG, "avi")->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(Writer, avc1_FFMPEG, "avc1", cv::CAP_FFMPEG, "mp4")->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(Export, avi, "avi")->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(Export, mp4, "mp4")->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

int main(int argc, char** argv) {
    qputenv("QT_QPA_PLATFORM", "offscreen");
    QGuiApplication app(argc, argv);  // fonts for the time strip
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
