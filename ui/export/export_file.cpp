#include "export/export_file.h"

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QImage>
#include <QImageWriter>
#include <QSaveFile>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace ctr::ui {

QString defaultExportName(const QString& base, const QString& what, const QString& ext, const QDateTime& when) {
    QString name = (base.isEmpty() ? QStringLiteral("ctrsense") : base) + QLatin1Char('_') + what +
                   QLatin1Char('_') + when.toString(QStringLiteral("yyyyMMdd-HHmmss"));
    for (QChar& c : name)
        if (c.unicode() < 32 || c == QLatin1Char(' ') || QStringLiteral("/\\:*?\"<>|").contains(c)) c = QLatin1Char('_');
    return name + QLatin1Char('.') + ext;
}

bool writeFileAtomically(const QString& path, const std::function<bool(QIODevice&, QString* error)>& write,
                         QString* error) {
    auto fail = [&](const QString& why) {
        if (error) *error = path + QStringLiteral(": ") + why;
        return false;
    };
    if (path.isEmpty()) return fail(QStringLiteral("no file name given"));
    const QFileInfo info(path);
    if (info.isDir()) return fail(QStringLiteral("is a folder"));
    if (!info.absoluteDir().exists()) return fail(QStringLiteral("the folder does not exist"));
    QSaveFile file(path);
    if (!file.open(QIODevice::WriteOnly)) return fail(file.errorString());
    QString why;
    if (!write(file, &why)) {
        file.cancelWriting();
        return fail(why.isEmpty() ? file.errorString() : why);
    }
    if (!file.commit()) return fail(file.errorString());  // a full disk shows here, at the flush
    return true;
}

bool saveImageAtomically(const QImage& image, const QString& path, QString* error) {
    if (image.isNull()) {
        if (error) *error = path + QStringLiteral(": no image to save");
        return false;
    }
    const QByteArray format = QFileInfo(path).suffix().toLower().toLatin1();
    return writeFileAtomically(
        path,
        [&](QIODevice& device, QString* why) {
            QImageWriter w(&device, format);
            if (w.write(image)) return true;
            *why = w.errorString();
            return false;
        },
        error);
}

PendingFile::PendingFile(QString path) : m_path(std::move(path)) {
    const QFileInfo info(m_path);
    const QString suffix = info.suffix();
    const QString stem = suffix.isEmpty() ? info.fileName() : info.completeBaseName();
    m_temp = info.dir().filePath(stem + QStringLiteral(".tmp") + (suffix.isEmpty() ? QString() : QLatin1Char('.') + suffix));
}

PendingFile::~PendingFile() {
    if (!m_committed) QFile::remove(m_temp);
}

bool PendingFile::commit(QString* error) {
    auto fail = [&](const QString& why) {
        QFile::remove(m_temp);
        if (error) *error = m_path + QStringLiteral(": ") + why;
        return false;
    };
    if (!QFileInfo::exists(m_temp)) return fail(QStringLiteral("nothing was written"));
    // rename(2) replaces an existing file in one step; QFile::rename refuses to.
    if (std::rename(QFile::encodeName(m_temp).constData(), QFile::encodeName(m_path).constData()) != 0)
        return fail(QString::fromLocal8Bit(std::strerror(errno)));
    m_committed = true;
    return true;
}

}  // namespace ctr::ui
