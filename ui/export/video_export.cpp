#include "export/video_export.h"

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QFont>
#include <QPainter>
#include <QtEndian>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cmath>
#include <exception>

#include "export/export_file.h"

// QImage::Format_RGB32 is 0xffRRGGBB per pixel, which is the bytes B, G, R, 0xff in memory on a
// little-endian machine: OpenCV's BGRA. The conversion below relies on it.
static_assert(Q_BYTE_ORDER == Q_LITTLE_ENDIAN, "RGB32 -> BGR assumes little-endian pixel bytes");

namespace ctr::ui {

namespace {

constexpr double kMinSpeed = 0.1, kMaxSpeed = 10.0;
constexpr int kMinFps = 1, kMaxFps = 120;
constexpr int kMinSide = 64, kMaxWidth = 3840, kMaxHeight = 2160;

int fourccCode(const QString& fourcc) {
    const QByteArray c = fourcc.toLatin1();
    return cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]);
}

bool isFourcc(const QString& s) {
    if (s.size() != 4) return false;
    for (QChar c : s)
        if (c.unicode() < 32 || c.unicode() > 126) return false;
    return true;
}

/// Paints frame k into `frame` (RGB32, the request's size). False and `why` on a producer's
/// failure.
bool composeInto(QImage& frame, const VideoRequest& request, const VideoProducers& producers, int k,
                 QString* why) {
    const VideoLayout layout = videoLayout(request.size);
    const double t = videoFrameTime(request, k);
    frame.fill(Qt::black);
    QPainter p(&frame);
    const struct {
        const FrameProducer& produce;
        QRect rect;
        const char* name;
    } parts[] = {{producers.scene, layout.scene, "the 3D view"}, {producers.plots, layout.plots, "the plots"}};
    for (const auto& part : parts) {
        auto fail = [&](const QString& reason) {
            if (why)
                *why = QStringLiteral("frame %1 (t = %2 s): %3 %4")
                           .arg(k)
                           .arg(t, 0, 'f', 3)
                           .arg(QString::fromLatin1(part.name), reason);
            return false;
        };
        if (!part.produce) return fail(QStringLiteral("has no producer"));
        QImage image;
        try {
            image = part.produce(t, part.rect.size());
        } catch (const std::exception& e) {
            return fail(QStringLiteral("failed: ") + QString::fromLocal8Bit(e.what()));
        }
        if (image.isNull()) return fail(QStringLiteral("gave no image"));
        // Same size: a plain copy; another size: scaled to the rectangle (smoothly, as a viewer
        // would; the producers are asked for the rectangle's size, so this is the exception).
        p.setRenderHint(QPainter::SmoothPixmapTransform, image.size() != part.rect.size());
        p.drawImage(part.rect, image);
    }
    // The strip: white on dark grey, the session time to the millisecond, the speed, the label.
    p.fillRect(layout.strip, QColor(32, 32, 32));
    QFont font;
    font.setPixelSize(std::max(10, layout.strip.height() * 2 / 3));
    p.setFont(font);
    p.setPen(Qt::white);
    QString text = QStringLiteral("t = %1 s   %2x").arg(t, 0, 'f', 3).arg(request.speed, 0, 'g', 3);
    if (!producers.label.isEmpty()) text += QStringLiteral("   ") + producers.label;
    p.drawText(layout.strip.adjusted(layout.strip.height() / 2, 0, 0, 0), Qt::AlignLeft | Qt::AlignVCenter, text);
    return true;
}

/// The folder and the name, before OpenCV (whose open only says "failed").
QString targetProblem(const QString& path) {
    const QFileInfo info(path);
    if (info.isDir()) return QStringLiteral("is a folder");
    const QFileInfo dir(info.absolutePath());
    if (!dir.exists()) return QStringLiteral("the folder does not exist");
    if (!dir.isDir()) return dir.absoluteFilePath() + QStringLiteral(" is not a folder");
    if (!dir.isWritable()) return QStringLiteral("the folder cannot be written");
    return {};
}

/// Empty if the finished file at `temp` holds `total` frames of `size`, else why not.
QString checkWritten(const QString& tempPath, const std::string& temp, int total, cv::Size size, bool mp4) {
    if (!mp4) {
        // RIFF chunks end to end: one "RIFF AVI " and, past 1 GB, OpenDML's "RIFF AVIX"
        // extensions, each 8 bytes + its size (padded to even); together exactly the file.
        QFile f(tempPath);
        if (!f.open(QIODevice::ReadOnly)) return QStringLiteral("the written file does not open: ") + f.errorString();
        const qint64 fileSize = f.size();
        qint64 pos = 0;
        while (pos < fileSize) {
            QByteArray head;
            if (f.seek(pos)) head = f.read(8);
            if (head.size() != 8 || !head.startsWith("RIFF")) break;
            const qint64 chunk = qFromLittleEndian<quint32>(head.constData() + 4);
            pos += 8 + chunk + (chunk & 1);
        }
        if (pos != fileSize)
            return QStringLiteral("the written file is incomplete: %1 bytes, its RIFF chunks say %2 (disk full?)")
                .arg(fileSize)
                .arg(pos);
    }
    cv::VideoCapture back(temp, cv::CAP_FFMPEG);
    if (!back.isOpened()) return QStringLiteral("the written file does not open (disk full?)");
    const double frames = back.get(cv::CAP_PROP_FRAME_COUNT);
    if (frames != total)
        return QStringLiteral("the written file holds %1 of %2 frames (disk full?)").arg(frames).arg(total);
    cv::Mat last;
    back.set(cv::CAP_PROP_POS_FRAMES, total - 1);
    if (!back.read(last) || last.cols != size.width || last.rows != size.height)
        return QStringLiteral("the written file's last frame does not decode (disk full?)");
    return {};
}

}  // namespace

int videoFrameCount(const VideoRequest& r) {
    if (!std::isfinite(r.fromT) || !std::isfinite(r.toT) || !(r.toT > r.fromT) || !std::isfinite(r.speed) ||
        !(r.speed > 0) || r.fps <= 0)
        return 0;
    const double n = std::round((r.toT - r.fromT) / r.speed * r.fps);
    return n > 1e8 ? 0 : static_cast<int>(n);
}

double videoFrameTime(const VideoRequest& r, int k) { return r.fromT + k * r.speed / r.fps; }

VideoLayout videoLayout(QSize size) {
    const int strip = std::max(16, size.height() / 24);
    const int top = size.height() - strip;
    const int half = size.width() / 2;
    return {QRect(0, 0, half, top), QRect(half, 0, size.width() - half, top), QRect(0, top, size.width(), strip)};
}

QString checkVideoRequest(const VideoRequest& r) {
    auto num = [](double v) { return QString::number(v, 'g', 10); };
    if (!std::isfinite(r.fromT) || !std::isfinite(r.toT))
        return QStringLiteral("range %1 .. %2 s: not a number").arg(num(r.fromT), num(r.toT));
    if (!(r.toT > r.fromT))
        return QStringLiteral("range %1 .. %2 s: the end must be after the start").arg(num(r.fromT), num(r.toT));
    if (!(r.speed >= kMinSpeed && r.speed <= kMaxSpeed))
        return QStringLiteral("speed %1: outside %2 .. %3").arg(num(r.speed), num(kMinSpeed), num(kMaxSpeed));
    if (r.fps < kMinFps || r.fps > kMaxFps)
        return QStringLiteral("fps %1: outside %2 .. %3").arg(r.fps).arg(kMinFps).arg(kMaxFps);
    const int w = r.size.width(), h = r.size.height();
    if (w < kMinSide || h < kMinSide || w > kMaxWidth || h > kMaxHeight)
        return QStringLiteral("size %1x%2: outside %3x%3 .. %4x%5").arg(w).arg(h).arg(kMinSide).arg(kMaxWidth).arg(kMaxHeight);
    if (w % 2 != 0 || h % 2 != 0)
        return QStringLiteral("size %1x%2: width and height must be even (4:2:0 video)").arg(w).arg(h);
    if (videoFrameCount(r) < 1)
        return QStringLiteral("range %1 .. %2 s at speed %3 and %4 fps: no frame").arg(num(r.fromT), num(r.toT), num(r.speed)).arg(r.fps);
    if (r.path.isEmpty()) return QStringLiteral("no output file given");
    const QString suffix = QFileInfo(r.path).suffix().toLower();
    if (suffix != QLatin1String("avi") && suffix != QLatin1String("mp4"))
        return QStringLiteral("%1: the extension must be .avi (MJPG) or .mp4 (H.264)").arg(r.path);
    if (suffix == QLatin1String("mp4")) {
        if (r.mp4Codecs.isEmpty()) return QStringLiteral("no MP4 codec to try");
        for (const QString& c : r.mp4Codecs)
            if (!isFourcc(c)) return QStringLiteral("MP4 codec \"%1\": not a four-character code").arg(c);
    }
    return {};
}

QImage composeVideoFrame(const VideoRequest& request, const VideoProducers& producers, int k, QString* error) {
    QImage frame(request.size, QImage::Format_RGB32);
    if (!composeInto(frame, request, producers, k, error)) return {};
    return frame;
}

std::optional<VideoSummary> writeVideo(const VideoRequest& request, const VideoProducers& producers,
                                       const session::RunControl& control, QString* error) {
    const auto start = std::chrono::steady_clock::now();
    auto fail = [&](const QString& why) -> std::optional<VideoSummary> {
        if (error) *error = (request.path.isEmpty() ? QStringLiteral("video") : request.path) + QStringLiteral(": ") + why;
        return std::nullopt;
    };
    if (const QString bad = checkVideoRequest(request); !bad.isEmpty()) return fail(bad);
    if (const QString bad = targetProblem(request.path); !bad.isEmpty()) return fail(bad);

    const int total = videoFrameCount(request);
    const cv::Size size(request.size.width(), request.size.height());
    PendingFile pending(request.path);  // removes NAME.tmp.EXT on every way out but commit
    const std::string temp = QFile::encodeName(pending.tempPath()).toStdString();

    // The codec: MJPG for AVI (FFmpeg's encoder, else OpenCV's own MJPEG writer); for MP4 the
    // request's list in order, FFmpeg only (OpenCV's own writer makes AVI only).
    VideoSummary summary;
    cv::VideoWriter writer;
    const bool mp4 = QFileInfo(request.path).suffix().toLower() == QLatin1String("mp4");
    QStringList tried;
    const QStringList codecs = mp4 ? request.mp4Codecs : QStringList{QStringLiteral("MJPG")};
    for (const QString& fourcc : codecs) {
        for (const int api : mp4 ? std::vector<int>{cv::CAP_FFMPEG} : std::vector<int>{cv::CAP_FFMPEG, cv::CAP_OPENCV_MJPEG}) {
            try {
                writer.open(temp, api, fourccCode(fourcc), request.fps, size, true);
            } catch (const cv::Exception&) {
                writer.release();  // an encoder that throws is one that cannot be used
            }
            if (writer.isOpened()) break;
        }
        if (writer.isOpened()) {
            summary.fourcc = fourcc;
            summary.backend = QString::fromStdString(writer.getBackendName());
            break;
        }
        tried << fourcc;
    }
    if (!writer.isOpened())
        return fail(QStringLiteral("cannot open for writing with %1 (no such encoder in this OpenCV/FFmpeg, "
                                   "or the folder refused the file)")
                        .arg(tried.join(QStringLiteral(", "))));
    if (!tried.isEmpty())
        summary.note = QStringLiteral("%1 unavailable: %2 used").arg(tried.join(QStringLiteral(", ")), summary.fourcc);

    // One frame buffer and one BGR matrix for the whole run.
    QImage frame(request.size, QImage::Format_RGB32);
    cv::Mat bgr(size, CV_8UC3);
    for (int k = 0; k < total; ++k) {
        if (control.cancel && control.cancel->load()) {
            writer.release();
            summary.cancelled = true;
            break;
        }
        QString why;
        if (!composeInto(frame, request, producers, k, &why)) {
            writer.release();
            return fail(why);
        }
        const cv::Mat bgra(size, CV_8UC4, frame.bits(), static_cast<std::size_t>(frame.bytesPerLine()));
        cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
        writer.write(bgr);
        summary.frames = k + 1;
        if (control.progress) control.progress(static_cast<std::size_t>(k + 1), static_cast<std::size_t>(total));
    }
    writer.release();
    if (!summary.cancelled) {
        // VideoWriter::write reports nothing: a full disk or a failing encoder shows only in the
        // file, so it is checked before it counts. The container must open and hold every frame
        // (AVI's header, MP4's sample table), the last frame must decode, and an AVI's RIFF size,
        // which FFmpeg's muxer rewrites at the very end, must be the file's: a full disk lets
        // that header update through (it is a write into the first bytes) while the frames or
        // the index after them were lost (measured: a 64 KiB limit kept a header saying 20
        // frames).
        if (const QString bad = checkWritten(pending.tempPath(), temp, total, size, mp4); !bad.isEmpty())
            return fail(bad);
        QString why;
        if (!pending.commit(&why)) {
            if (error) *error = why;  // already "<path>: <reason>"
            return std::nullopt;
        }
    }
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary.framesPerSecond = summary.seconds > 0 ? summary.frames / summary.seconds : 0;
    return summary;
}

}  // namespace ctr::ui
