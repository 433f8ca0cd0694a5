// Issue 12's video export (ui/export/video_export.h) with test producers that paint a known
// code: each producer writes round(t * 100) as 10 black/white bars (its time to the centisecond)
// under a band of its own colour (the scene pure red, the plots pure blue, so a swapped channel
// order fails). The file is read back with OpenCV's VideoCapture (FFmpeg), every frame decoded.
// No OpenGL, no libQt5.

#include <QDir>
#include <QFile>
#include <QPainter>
#include <QTemporaryDir>
#include <QtTest>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <sys/resource.h>
#include <unistd.h>
#include <atomic>
#include <csignal>
#include <cmath>

#include "export/video_export.h"

using namespace ctr::ui;

namespace {

constexpr int kBits = 10;

/// A producer painting the code of round(t * 100) (mod 1024) under a band of `band`; it records
/// the times and sizes it was asked for.
struct CodePainter {
    QColor band;
    std::vector<double>* times = nullptr;
    std::vector<QSize>* sizes = nullptr;
    QImage operator()(double t, QSize size) const {
        if (times) times->push_back(t);
        if (sizes) sizes->push_back(size);
        QImage img(size, QImage::Format_RGB32);
        img.fill(Qt::gray);
        QPainter p(&img);
        p.fillRect(0, 0, size.width(), size.height() / 2, band);
        const int code = static_cast<int>(std::lround(t * 100)) & ((1 << kBits) - 1);
        const int barW = size.width() / kBits;
        for (int b = 0; b < kBits; ++b)
            p.fillRect(b * barW, size.height() / 2, barW, size.height() / 2, (code >> b) & 1 ? Qt::white : Qt::black);
        return img;
    }
};

VideoProducers codeProducers(std::vector<double>* sceneTimes = nullptr, std::vector<QSize>* sceneSizes = nullptr) {
    return {CodePainter{QColor(255, 0, 0), sceneTimes, sceneSizes}, CodePainter{QColor(0, 0, 255)},
            QStringLiteral("test")};
}

/// Mean BGR of a w x h patch centred at (cx, cy).
cv::Scalar patchMean(const cv::Mat& bgr, int cx, int cy, int w, int h) {
    return cv::mean(bgr(cv::Rect(cx - w / 2, cy - h / 2, w, h)));
}

/// Lossy codecs: MJPG at FFmpeg's default quality with 4:2:0 chroma (and H.264 for the MP4's
/// last frame) put the mean of a patch, the inner half of a flat 32 px bar or band, at most 3.7
/// levels (of 255) off what was painted (measured, Debian 12's FFmpeg 5.1; the ringing stays
/// near the edges). The tolerance is 40: room for other encoders, and far below the 255 between
/// a bar's two values and between a band's channels.
constexpr double kTolerance = 40;

/// Decodes the producer's code in `rect` of a decoded frame; -1 (and `why`) when a bar or the
/// band is not within kTolerance of what the painter draws.
int decode(const cv::Mat& bgr, const QRect& rect, const cv::Scalar& bandBgr, QString* why) {
    const int barW = rect.width() / kBits;
    const int barH = rect.height() / 2;
    const cv::Scalar band = patchMean(bgr, rect.x() + rect.width() / 2, rect.y() + rect.height() / 4,
                                      rect.width() / 2, barH / 2);
    for (int c = 0; c < 3; ++c)
        if (std::abs(band[c] - bandBgr[c]) > kTolerance) {
            *why = QStringLiteral("band channel %1 is %2, not %3").arg(c).arg(band[c]).arg(bandBgr[c]);
            return -1;
        }
    int code = 0;
    for (int b = 0; b < kBits; ++b) {
        const cv::Scalar m = patchMean(bgr, rect.x() + b * barW + barW / 2, rect.y() + barH + barH / 2, barW / 2, barH / 2);
        const double v = (m[0] + m[1] + m[2]) / 3;
        if (v > 255 - kTolerance)
            code |= 1 << b;
        else if (v > kTolerance) {
            *why = QStringLiteral("bar %1 is %2, neither black nor white").arg(b).arg(v);
            return -1;
        }
    }
    return code;
}

struct ReadBack {
    double countProperty = -1, fps = -1;
    int width = 0, height = 0;
    std::vector<cv::Mat> frames;
};

ReadBack readBack(const QString& path) {
    ReadBack r;
    cv::VideoCapture cap(QFile::encodeName(path).toStdString(), cv::CAP_FFMPEG);
    if (!cap.isOpened()) return r;
    r.countProperty = cap.get(cv::CAP_PROP_FRAME_COUNT);
    r.fps = cap.get(cv::CAP_PROP_FPS);
    r.width = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
    r.height = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
    cv::Mat f;
    while (cap.read(f)) r.frames.push_back(f.clone());
    return r;
}

QStringList entries(const QString& dir) {
    return QDir(dir).entryList(QDir::Files | QDir::Hidden | QDir::NoDotAndDotDot);
}

VideoRequest request(const QString& path, double from, double to, double speed = 1, int fps = 10) {
    VideoRequest r;
    r.fromT = from;
    r.toT = to;
    r.speed = speed;
    r.fps = fps;
    r.size = QSize(640, 360);
    r.path = path;
    return r;
}

}  // namespace

class TstVideoExport : public QObject {
    Q_OBJECT
private slots:
    void noQt5LibraryMapped();
    void frameCountAndTimes();
    void layoutSplitsTheFrame();
    void aviHasEveryFrameAtItsTime();
    void speedTwoHalvesTheFrames();
    void mp4SaysWhichCodec();
    void mp4FallsBackOrRefuses();
    void cancelHalfWayLeavesNoFile();
    void badFoldersLeaveNoFile();
    void fullDiskLeavesTheOldFile();
    void badRequests_data();
    void badRequests();
    void producerFailureNamesTheFrame();
};

void TstVideoExport::noQt5LibraryMapped() {
    // OpenCV's videoio must come without highgui (Qt 5): nothing of Qt 5 in this process.
    cv::VideoWriter touch;  // make sure videoio is loaded and used
    QVERIFY(!touch.isOpened());
    QFile maps(QStringLiteral("/proc/self/maps"));
    QVERIFY(maps.open(QIODevice::ReadOnly));
    const QByteArray text = maps.readAll();
    QVERIFY2(!text.contains("libQt5"), "a Qt 5 library is mapped (OpenCV's highgui?)");
    QVERIFY(!text.contains("libopencv_highgui"));
    QVERIFY(text.contains("libopencv_videoio"));
}

void TstVideoExport::frameCountAndTimes() {
    // round((T1 - T0) / X * N) frames, t_k = T0 + k X / N.
    VideoRequest r = request("x.avi", 2.0, 12.0, 1.0, 30);
    QCOMPARE(videoFrameCount(r), 300);
    QCOMPARE(videoFrameTime(r, 0), 2.0);
    QVERIFY(std::abs(videoFrameTime(r, 299) - (2.0 + 299.0 / 30)) < 1e-12);
    r.speed = 2;
    QCOMPARE(videoFrameCount(r), 150);
    r.speed = 0.1;
    QCOMPARE(videoFrameCount(r), 3000);
    r.speed = 3;  // 10 / 3 * 30 = 100 exactly; 1 s / 3 * 30 = 10
    QCOMPARE(videoFrameCount(r), 100);
    r.toT = 2.0 + 1.01;  // 1.01 / 3 * 30 = 10.1 -> 10
    QCOMPARE(videoFrameCount(r), 10);
    r.toT = r.fromT;
    QCOMPARE(videoFrameCount(r), 0);
}

void TstVideoExport::layoutSplitsTheFrame() {
    const VideoLayout l = videoLayout(QSize(1280, 720));
    QCOMPARE(l.scene, QRect(0, 0, 640, 690));
    QCOMPARE(l.plots, QRect(640, 0, 640, 690));
    QCOMPARE(l.strip, QRect(0, 690, 1280, 30));
    const VideoLayout small = videoLayout(QSize(64, 64));
    QCOMPARE(small.strip.height(), 16);
    QCOMPARE(small.scene.width() + small.plots.width(), 64);
}

void TstVideoExport::aviHasEveryFrameAtItsTime() {
    QTemporaryDir tmp;
    const QString path = tmp.filePath("replay.avi");
    // 1.00 .. 3.00 s in real time at 10 fps: 20 frames showing 1.0, 1.1, ... 2.9 s.
    const VideoRequest r = request(path, 1.0, 3.0);
    std::vector<double> times;
    std::vector<QSize> sizes;
    std::vector<std::size_t> progress;
    ctr::session::RunControl control;
    control.progress = [&](std::size_t done, std::size_t total) {
        QCOMPARE(total, std::size_t{20});
        progress.push_back(done);
    };
    QString error;
    const auto summary = writeVideo(r, codeProducers(&times, &sizes), control, &error);
    QVERIFY2(summary, qPrintable(error));
    QCOMPARE(summary->frames, 20);
    QCOMPARE(summary->fourcc, QString("MJPG"));
    QVERIFY(summary->note.isEmpty());
    QVERIFY(!summary->cancelled);
    QVERIFY(summary->framesPerSecond > 0);
    QCOMPARE(progress.size(), std::size_t{20});
    for (std::size_t i = 0; i < progress.size(); ++i) QCOMPARE(progress[i], i + 1);
    QCOMPARE(times.size(), std::size_t{20});
    const VideoLayout layout = videoLayout(r.size);
    for (std::size_t k = 0; k < times.size(); ++k) {
        QVERIFY(std::abs(times[k] - (1.0 + 0.1 * static_cast<double>(k))) < 1e-12);
        QCOMPARE(sizes[k], layout.scene.size());
    }
    QCOMPARE(entries(tmp.path()), QStringList{"replay.avi"});  // no NAME.tmp.avi left

    const ReadBack back = readBack(path);
    QCOMPARE(back.countProperty, 20.0);
    QVERIFY(std::abs(back.fps - 10.0) < 1e-6);
    QCOMPARE(back.width, 640);
    QCOMPARE(back.height, 360);
    QCOMPARE(back.frames.size(), std::size_t{20});
    cv::Mat first, last;
    for (int k = 0; k < 20; ++k) {
        const cv::Mat& f = back.frames[static_cast<std::size_t>(k)];
        QCOMPARE(f.cols, 640);
        QCOMPARE(f.rows, 360);
        const int expected = 100 + 10 * k;  // round(t_k * 100)
        QString why;
        QCOMPARE(decode(f, layout.scene, cv::Scalar(0, 0, 255), &why), expected);  // red is BGR (0,0,255)
        QVERIFY2(why.isEmpty(), qPrintable(why));
        QCOMPARE(decode(f, layout.plots, cv::Scalar(255, 0, 0), &why), expected);
        QVERIFY2(why.isEmpty(), qPrintable(why));
    }
    // The strip carries the time: it differs between the first and the last frame.
    const cv::Rect strip(layout.strip.x(), layout.strip.y(), layout.strip.width(), layout.strip.height());
    cv::Mat diff;
    cv::absdiff(back.frames.front()(strip), back.frames.back()(strip), diff);
    QVERIFY(cv::norm(diff, cv::NORM_L1) > 1000);
}

void TstVideoExport::speedTwoHalvesTheFrames() {
    QTemporaryDir tmp;
    const QString path = tmp.filePath("fast.avi");
    QString error;
    const auto summary = writeVideo(request(path, 1.0, 3.0, 2.0), codeProducers(), {}, &error);
    QVERIFY2(summary, qPrintable(error));
    QCOMPARE(summary->frames, 10);  // half of aviHasEveryFrameAtItsTime's 20
    const ReadBack back = readBack(path);
    QCOMPARE(back.countProperty, 10.0);
    QCOMPARE(back.frames.size(), std::size_t{10});
    const VideoLayout layout = videoLayout(QSize(640, 360));
    for (int k = 0; k < 10; ++k) {
        QString why;
        QCOMPARE(decode(back.frames[static_cast<std::size_t>(k)], layout.scene, cv::Scalar(0, 0, 255), &why),
                 100 + 20 * k);  // t_k = 1 + 0.2 k
    }
}

void TstVideoExport::mp4SaysWhichCodec() {
    QTemporaryDir tmp;
    const QString path = tmp.filePath("replay.mp4");
    QString error;
    const auto summary = writeVideo(request(path, 0.5, 2.0), codeProducers(), {}, &error);
    QVERIFY2(summary, qPrintable(error));
    qInfo("MP4 codec: %s (%s)%s%s", qPrintable(summary->fourcc), qPrintable(summary->backend),
          summary->note.isEmpty() ? "" : ": ", qPrintable(summary->note));
    QVERIFY(QStringList({"avc1", "H264", "mp4v"}).contains(summary->fourcc));
    QCOMPARE(summary->note.isEmpty(), summary->fourcc == "avc1");  // a note iff not the first choice
    QCOMPARE(summary->frames, 15);
    const ReadBack back = readBack(path);
    QCOMPARE(back.countProperty, 15.0);
    QCOMPARE(back.frames.size(), std::size_t{15});
    QCOMPARE(back.width, 640);
    // Lossy, but the code is still there in the last frame (t = 1.9 s).
    QString why;
    QCOMPARE(decode(back.frames.back(), videoLayout(QSize(640, 360)).scene, cv::Scalar(0, 0, 255), &why), 190);
    QCOMPARE(entries(tmp.path()), QStringList{"replay.mp4"});
}

void TstVideoExport::mp4FallsBackOrRefuses() {
    QTemporaryDir tmp;
    QString error;
    // "QQQQ" is no codec: the next one is used and the note says what was skipped.
    VideoRequest r = request(tmp.filePath("b.mp4"), 0.0, 0.5);
    r.mp4Codecs = {"QQQQ", "mp4v"};
    const auto summary = writeVideo(r, codeProducers(), {}, &error);
    QVERIFY2(summary, qPrintable(error));
    QCOMPARE(summary->fourcc, QString("mp4v"));
    QCOMPARE(summary->note, QString("QQQQ unavailable: mp4v used"));
    QCOMPARE(readBack(r.path).frames.size(), std::size_t{5});
    // None that opens: refused, one line, nothing written.
    r.path = tmp.filePath("c.mp4");
    r.mp4Codecs = {"QQQQ"};
    QVERIFY(!writeVideo(r, codeProducers(), {}, &error));
    QVERIFY2(error.startsWith(r.path + ": cannot open for writing with QQQQ"), qPrintable(error));
    QVERIFY(!error.contains('\n'));
    QCOMPARE(entries(tmp.path()), QStringList{"b.mp4"});
}

void TstVideoExport::cancelHalfWayLeavesNoFile() {
    QTemporaryDir tmp;
    const QString path = tmp.filePath("old.avi");
    {
        QFile old(path);
        QVERIFY(old.open(QIODevice::WriteOnly));
        old.write("old");
    }
    std::atomic<bool> cancel{false};
    std::size_t last = 0;
    ctr::session::RunControl control;
    control.cancel = &cancel;
    control.progress = [&](std::size_t done, std::size_t total) {
        last = done;
        if (done == total / 2) cancel = true;
    };
    QString error;
    const auto summary = writeVideo(request(path, 0.0, 2.0), codeProducers(), control, &error);
    QVERIFY2(summary, qPrintable(error));
    QVERIFY(summary->cancelled);
    QCOMPARE(summary->frames, 10);  // stopped at the next frame after 10 of 20
    QCOMPARE(last, std::size_t{10});
    QCOMPARE(entries(tmp.path()), QStringList{"old.avi"});  // no temp; the old file untouched
    QFile old(path);
    QVERIFY(old.open(QIODevice::ReadOnly));
    QCOMPARE(old.readAll(), QByteArray("old"));
}

void TstVideoExport::badFoldersLeaveNoFile() {
    QTemporaryDir tmp;
    QString error;
    const QString missing = tmp.filePath("nope/x.avi");
    QVERIFY(!writeVideo(request(missing, 0, 1), codeProducers(), {}, &error));
    QCOMPARE(error, missing + ": the folder does not exist");
    QDir(tmp.path()).mkdir("d.avi");
    QVERIFY(!writeVideo(request(tmp.filePath("d.avi"), 0, 1), codeProducers(), {}, &error));
    QCOMPARE(error, tmp.filePath("d.avi") + ": is a folder");
    // A folder no one can write: /proc refuses new files even to root (who ignores modes).
    QVERIFY(!writeVideo(request("/proc/ctrsense-video.avi", 0, 1), codeProducers(), {}, &error));
    QVERIFY2(error.startsWith("/proc/ctrsense-video.avi: "), qPrintable(error));
    QVERIFY(!QFile::exists("/proc/ctrsense-video.avi") && !QFile::exists("/proc/ctrsense-video.tmp.avi"));
    if (geteuid() != 0) {  // a read-only folder by its mode (root would write it anyway)
        const QString ro = tmp.filePath("ro");
        QDir(tmp.path()).mkdir("ro");
        QFile::setPermissions(ro, QFile::ReadOwner | QFile::ExeOwner);
        QVERIFY(!writeVideo(request(ro + "/x.avi", 0, 1), codeProducers(), {}, &error));
        QCOMPARE(error, ro + "/x.avi: the folder cannot be written");
        QFile::setPermissions(ro, QFile::ReadOwner | QFile::WriteOwner | QFile::ExeOwner);
        QVERIFY(entries(ro).isEmpty());
    }
    QCOMPARE(entries(tmp.path()), QStringList{});
}

void TstVideoExport::fullDiskLeavesTheOldFile() {
    // A file-size limit stands in for a full disk (as in tst_export_file): 64 KiB, where the
    // 20 frames of noise-free bars take about 200 KB. VideoWriter::write says nothing; the
    // read-back must catch it.
    QTemporaryDir tmp;
    const QString path = tmp.filePath("clip.avi");
    QString error;
    QVERIFY2(writeVideo(request(path, 0, 0.5), codeProducers(), {}, &error), qPrintable(error));
    const auto before = QFileInfo(path).size();
    rlimit old{};
    QCOMPARE(getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 64 * 1024;
    QCOMPARE(setrlimit(RLIMIT_FSIZE, &small), 0);
    const auto summary = writeVideo(request(path, 0, 2.0), codeProducers(), {}, &error);
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
    QVERIFY(!summary);
    QVERIFY2(error.startsWith(path + ": the written file"), qPrintable(error));
    QCOMPARE(QFileInfo(path).size(), before);
    QCOMPARE(readBack(path).frames.size(), std::size_t{5});
    QCOMPARE(entries(tmp.path()), QStringList{"clip.avi"});
}

void TstVideoExport::badRequests_data() {
    QTest::addColumn<double>("from");
    QTest::addColumn<double>("to");
    QTest::addColumn<double>("speed");
    QTest::addColumn<int>("fps");
    QTest::addColumn<QSize>("size");
    QTest::addColumn<QString>("name");
    QTest::addColumn<QString>("message");
    const QSize hd(1280, 720);
    QTest::newRow("reversed") << 3.0 << 1.0 << 1.0 << 30 << hd << "a.avi" << "range 3 .. 1 s: the end must be after the start";
    QTest::newRow("nan") << qQNaN() << 1.0 << 1.0 << 30 << hd << "a.avi" << "range nan .. 1 s: not a number";
    QTest::newRow("slow") << 0.0 << 1.0 << 0.05 << 30 << hd << "a.avi" << "speed 0.05: outside 0.1 .. 10";
    QTest::newRow("fast") << 0.0 << 1.0 << 11.0 << 30 << hd << "a.avi" << "speed 11: outside 0.1 .. 10";
    QTest::newRow("fps") << 0.0 << 1.0 << 1.0 << 0 << hd << "a.avi" << "fps 0: outside 1 .. 120";
    QTest::newRow("odd") << 0.0 << 1.0 << 1.0 << 30 << QSize(641, 360) << "a.avi"
                         << "size 641x360: width and height must be even (4:2:0 video)";
    QTest::newRow("huge") << 0.0 << 1.0 << 1.0 << 30 << QSize(7680, 4320) << "a.avi"
                          << "size 7680x4320: outside 64x64 .. 3840x2160";
    QTest::newRow("short") << 0.0 << 0.01 << 1.0 << 30 << hd << "a.avi"
                           << "range 0 .. 0.01 s at speed 1 and 30 fps: no frame";
    QTest::newRow("mkv") << 0.0 << 1.0 << 1.0 << 30 << hd << "a.mkv"
                         << "a.mkv: the extension must be .avi (MJPG) or .mp4 (H.264)";
}

void TstVideoExport::badRequests() {
    QFETCH(double, from);
    QFETCH(double, to);
    QFETCH(double, speed);
    QFETCH(int, fps);
    QFETCH(QSize, size);
    QFETCH(QString, name);
    QFETCH(QString, message);
    QTemporaryDir tmp;
    VideoRequest r = request(tmp.filePath(name), from, to, speed, fps);
    r.size = size;
    QString error;
    QVERIFY(!writeVideo(r, codeProducers(), {}, &error));
    QVERIFY2(error.endsWith(message), qPrintable(error));
    QVERIFY(error.startsWith(r.path + ": "));
    QVERIFY(entries(tmp.path()).isEmpty());
}

void TstVideoExport::producerFailureNamesTheFrame() {
    QTemporaryDir tmp;
    const QString path = tmp.filePath("p.avi");
    VideoProducers p = codeProducers();
    p.plots = [](double t, QSize size) {
        if (t > 0.25) throw std::runtime_error("no wrench sample");
        return CodePainter{Qt::blue}(t, size);
    };
    QString error;
    QVERIFY(!writeVideo(request(path, 0, 1), p, {}, &error));
    QCOMPARE(error, path + ": frame 3 (t = 0.300 s): the plots failed: no wrench sample");
    p.scene = [](double, QSize) { return QImage(); };
    QVERIFY(!writeVideo(request(path, 0, 1), p, {}, &error));
    QCOMPARE(error, path + ": frame 0 (t = 0.000 s): the 3D view gave no image");
    p.scene = nullptr;
    QVERIFY(!writeVideo(request(path, 0, 1), p, {}, &error));
    QCOMPARE(error, path + ": frame 0 (t = 0.000 s): the 3D view has no producer");
    QVERIFY(entries(tmp.path()).isEmpty());
    // composeVideoFrame gives the same frame the writer encodes: the code in both halves.
    const QImage frame = composeVideoFrame(request(path, 0, 1), codeProducers(), 7, &error);
    QCOMPARE(frame.size(), QSize(640, 360));
    const VideoLayout l = videoLayout(frame.size());
    QCOMPARE(frame.pixelColor(l.scene.x() + 5, 5), QColor(255, 0, 0));
    QCOMPARE(frame.pixelColor(l.plots.x() + 5, 5), QColor(0, 0, 255));
}

QTEST_MAIN(TstVideoExport)  // QGuiApplication: the time strip paints text
#include "tst_video_export.moc"
