#pragma once
/// Video of a replay (issue 12): the 3D view and the wrench plots side by side over a range of
/// session time, a time strip below, encoded by OpenCV's VideoWriter (MJPG in AVI; H.264 in MP4
/// where an encoder exists). The frames come from injected producers, so the engine knows
/// neither VTK nor the plots: the GUI and `ctrsense-cli video` pass the offscreen scene renderer
/// and the plot painter. Qt Gui and core only in this header (no OpenCV type).

#include <QImage>
#include <QRect>
#include <QSize>
#include <QString>
#include <QStringList>
#include <functional>
#include <optional>

#include <ctr/reestimate.h>  // session::RunControl: progress and cancel, as re-estimation has them

namespace ctr::ui {

/// One picture of the replay at session time `t` (s from the session's start), `size` pixels.
/// Called on the exporting thread, in order of t. An image of another size is scaled to fit; a
/// null image or an exception fails the export (the message names the frame and the producer).
using FrameProducer = std::function<QImage(double t, QSize size)>;

struct VideoProducers {
    FrameProducer scene;  ///< the 3D view, left
    FrameProducer plots;  ///< the wrench plots, right
    /// Burnt into the time strip after the time and the speed (the session's name, say).
    QString label;
};

/// What to export. The range is session time; the video plays it `speed` times as fast as
/// real time, `fps` frames per second of video.
struct VideoRequest {
    double fromT = 0;      ///< s, T0
    double toT = 0;        ///< s, T1 > T0
    double speed = 1.0;    ///< X, 0.1 .. 10 (1 = real time)
    int fps = 30;          ///< N, 1 .. 120
    QSize size{1280, 720};  ///< whole frame, even width and height, 64x64 .. 3840x2160
    /// The output: ".avi" is MJPG in AVI; ".mp4" tries `mp4Codecs` in order (H.264 first) and
    /// falls back to MPEG-4 Part 2 (`mp4v`), which every FFmpeg has, saying so in the summary's
    /// note: an MP4 is still what was asked for, and the note says which codec it holds.
    QString path;
    /// Four-character codes tried for ".mp4", in order (the first that opens is used).
    QStringList mp4Codecs{QStringLiteral("avc1"), QStringLiteral("H264"), QStringLiteral("mp4v")};
};

struct VideoSummary {
    int frames = 0;          ///< frames written (all of them unless cancelled)
    QString fourcc;          ///< the codec used: "MJPG", "avc1", "H264" or "mp4v"
    QString backend;         ///< OpenCV's videoio backend, "FFMPEG" (or "CV_MJPEG" for AVI)
    /// Empty, or why the codec is not the first choice ("avc1, H264 unavailable: mp4v used").
    QString note;
    double seconds = 0;      ///< wall time, producers and encoder together
    double framesPerSecond = 0;  ///< frames / seconds: >= 2 fps of the request is 2x real time
    bool cancelled = false;  ///< the cancel flag stopped it; no file was left
};

/// round((T1 - T0) / X * N): the frame count of the request (0 if its numbers are not valid).
int videoFrameCount(const VideoRequest& request);
/// t_k = T0 + k * X / N, the session time frame k shows (s).
double videoFrameTime(const VideoRequest& request, int k);

/// Where the parts go in a frame of `size`: the scene in the left half, the plots in the right
/// half, the time strip (about 1/24 of the height, at least 16 px) across the bottom.
struct VideoLayout {
    QRect scene, plots, strip;
};
VideoLayout videoLayout(QSize size);

/// Empty if the request is valid, else one line naming the field and the bad value ("speed
/// 12: outside 0.1 .. 10"). Does not look at the disk.
QString checkVideoRequest(const VideoRequest& request);

/// Frame `k` of the request: the producers' images at t_k in their rectangles and the strip
/// "t = 12.345 s   2x   <label>". Format_RGB32. Empty and `error` on a producer's failure.
QImage composeVideoFrame(const VideoRequest& request, const VideoProducers& producers, int k,
                         QString* error);

/// Writes the video: frames 0 .. videoFrameCount() - 1 composed and encoded into
/// "NAME.tmp.EXT" beside the path (PendingFile), which is read back (its frame count must
/// match) and renamed over the path when complete. `control.progress(done, total)` after each
/// frame; a cancel flag that becomes true stops at the next frame and removes the file (the
/// summary says cancelled). On failure: nullopt and `error` = one line "<path>: <reason>" (an
/// invalid request, no such folder, a folder that cannot be written, no codec, a producer's
/// failure, a write that did not reach the disk); no file is left and an old file of the same
/// name is untouched.
std::optional<VideoSummary> writeVideo(const VideoRequest& request, const VideoProducers& producers,
                                       const session::RunControl& control, QString* error);

}  // namespace ctr::ui
