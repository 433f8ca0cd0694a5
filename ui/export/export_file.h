#pragma once
/// What every export (issue 12: images, SVG, video, PDF) shares about its file: the default
/// name, and a write that leaves either the complete new file or nothing (never a half file,
/// never a destroyed old one). Qt Core and Gui only.

#include <QDateTime>
#include <QString>
#include <functional>

class QIODevice;
class QImage;

namespace ctr::ui {

/// "<base>_<what>_<yyyyMMdd-HHmmss>.<ext>": `base` is the session's folder name (or "ctrsense"
/// when empty), `what` the kind ("3d", "plots", "video", "report"); characters that are unsafe
/// in a file name (/ \ : * ? " < > | and control characters, spaces) become '_'.
QString defaultExportName(const QString& base, const QString& what, const QString& ext,
                          const QDateTime& when = QDateTime::currentDateTime());

/// Writes `path` through QSaveFile: `write` fills a temporary file in the same folder, which
/// replaces `path` only when `write` returned true and every byte reached the disk. On failure
/// `error` (if given) is one line naming the path and the reason ("<path>: <reason>") and no
/// file is left behind (an existing `path` is untouched).
bool writeFileAtomically(const QString& path, const std::function<bool(QIODevice&, QString* error)>& write,
                         QString* error);

/// An image in the format of the path's suffix (png, jpg, bmp, ...), atomically as above.
bool saveImageAtomically(const QImage& image, const QString& path, QString* error);

/// For writers that take a file name rather than a device (OpenCV's VideoWriter picks the
/// container from the extension): a temporary name beside `path`, "NAME.tmp.EXT", which
/// commit() renames over `path`; the destructor removes it unless committed.
class PendingFile {
public:
    explicit PendingFile(QString path);
    ~PendingFile();
    PendingFile(const PendingFile&) = delete;
    PendingFile& operator=(const PendingFile&) = delete;

    const QString& path() const { return m_path; }
    const QString& tempPath() const { return m_temp; }
    /// Renames the temporary file over path(); false (and `error`) if it is missing or the
    /// rename fails, then the temporary file is removed.
    bool commit(QString* error);

private:
    QString m_path, m_temp;
    bool m_committed = false;
};

}  // namespace ctr::ui
