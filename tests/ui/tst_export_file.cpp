// Issue 12's file rules for every export: default names carry the session and the time; a
// write leaves the complete new file or nothing (a failing writer, a full disk, a missing
// folder), and an old file of the same name survives a failed write.

#include <QDir>
#include <QFile>
#include <QImage>
#include <QTemporaryDir>
#include <QtTest>

#include <sys/resource.h>
#include <csignal>

#include <random>

#include "export/export_file.h"

using namespace ctr::ui;

namespace {

QStringList entries(const QTemporaryDir& d) {
    return QDir(d.path()).entryList(QDir::Files | QDir::Hidden | QDir::NoDotAndDotDot);
}

QImage noise(int w, int h) {
    QImage img(w, h, QImage::Format_RGB32);
    std::mt19937 rng(5);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img.setPixel(x, y, static_cast<uint>(rng()) | 0xff000000u);
    return img;
}

}  // namespace

class TestExportFile : public QObject {
    Q_OBJECT
private slots:
    void defaultNames();
    void imageRoundTripAndReplace();
    void failuresLeaveNoFile();
    void fullDiskLeavesTheOldFile();
    void pendingFileRenamesOrRemoves();
};

void TestExportFile::defaultNames() {
    const QDateTime when(QDate(2026, 12, 15), QTime(20, 5, 9));
    QCOMPARE(defaultExportName("session-20261215-101500", "3d", "png", when),
             QString("session-20261215-101500_3d_20261215-200509.png"));
    QCOMPARE(defaultExportName("", "report", "pdf", when), QString("ctrsense_report_20261215-200509.pdf"));
    QCOMPARE(defaultExportName("run 1/a:b*?", "plots", "svg", when), QString("run_1_a_b___plots_20261215-200509.svg"));
}

void TestExportFile::imageRoundTripAndReplace() {
    QTemporaryDir tmp;
    const QString path = tmp.filePath("a.png");
    const QImage img = noise(64, 48);
    QString error;
    QVERIFY2(saveImageAtomically(img, path, &error), qPrintable(error));
    QImage back(path);
    QCOMPARE(back.size(), QSize(64, 48));
    QCOMPARE(back.convertToFormat(QImage::Format_RGB32), img);
    // Replacing: the new image whole, nothing else left in the folder.
    QVERIFY2(saveImageAtomically(noise(10, 7), path, &error), qPrintable(error));
    QCOMPARE(QImage(path).size(), QSize(10, 7));
    QCOMPARE(entries(tmp), QStringList{"a.png"});
}

void TestExportFile::failuresLeaveNoFile() {
    QTemporaryDir tmp;
    QString error;
    // The writer fails half-way: nothing is left, the reason is the writer's.
    QVERIFY(!writeFileAtomically(
        tmp.filePath("half.svg"),
        [](QIODevice& d, QString* why) {
            d.write("<svg>");
            *why = "the plot had no data";
            return false;
        },
        &error));
    QCOMPARE(error, tmp.filePath("half.svg") + ": the plot had no data");
    QVERIFY(entries(tmp).isEmpty());
    // No such folder; a folder in the way; a null image.
    QVERIFY(!saveImageAtomically(noise(4, 4), tmp.filePath("nope/x.png"), &error));
    QVERIFY2(error.contains("nope/x.png: the folder does not exist"), qPrintable(error));
    QDir(tmp.path()).mkdir("d.png");
    QVERIFY(!saveImageAtomically(noise(4, 4), tmp.filePath("d.png"), &error));
    QVERIFY2(error.endsWith("d.png: is a folder"), qPrintable(error));
    QVERIFY(!saveImageAtomically(QImage(), tmp.filePath("e.png"), &error));
    QVERIFY2(error.endsWith("e.png: no image to save"), qPrintable(error));
    QVERIFY(!saveImageAtomically(noise(4, 4), tmp.filePath("f.nosuchformat"), &error));
    QCOMPARE(entries(tmp), QStringList{});  // d.png is a folder, not a file
}

void TestExportFile::fullDiskLeavesTheOldFile() {
    // A file-size limit stands in for a full disk (root ignores permissions, not this):
    // the write of a 320 KB BMP fails at 64 KiB; the old file is untouched, no temp remains.
    // (BMP, not PNG: Qt's PNG writer leaks its row buffer when libpng fails mid-write, which
    // LeakSanitizer reports; the atomic write is the same whatever the format.)
    QTemporaryDir tmp;
    const QString path = tmp.filePath("old.bmp");
    QString error;
    QVERIFY(saveImageAtomically(noise(8, 8), path, &error));
    const QByteArray before = [&] {
        QFile f(path);
        f.open(QIODevice::ReadOnly);
        return f.readAll();
    }();
    rlimit old{};
    QCOMPARE(getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 64 * 1024;
    QCOMPARE(setrlimit(RLIMIT_FSIZE, &small), 0);
    const bool ok = saveImageAtomically(noise(400, 200), path, &error);
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
    QVERIFY(!ok);
    QVERIFY2(error.startsWith(path + ": "), qPrintable(error));
    QFile f(path);
    QVERIFY(f.open(QIODevice::ReadOnly));
    QCOMPARE(f.readAll(), before);
    QCOMPARE(entries(tmp), QStringList{"old.bmp"});
}

void TestExportFile::pendingFileRenamesOrRemoves() {
    QTemporaryDir tmp;
    QString error;
    {
        PendingFile p(tmp.filePath("clip.avi"));
        QCOMPARE(p.tempPath(), tmp.filePath("clip.tmp.avi"));
        QFile f(p.tempPath());
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("frames");
        f.close();
        QVERIFY2(p.commit(&error), qPrintable(error));
    }
    QCOMPARE(entries(tmp), QStringList{"clip.avi"});
    {
        PendingFile p(tmp.filePath("clip.avi"));  // cancelled: the old one stays, no temp
        QFile f(p.tempPath());
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("half");
    }
    QCOMPARE(entries(tmp), QStringList{"clip.avi"});
    QFile f(tmp.filePath("clip.avi"));
    QVERIFY(f.open(QIODevice::ReadOnly));
    QCOMPARE(f.readAll(), QByteArray("frames"));
    PendingFile nothing(tmp.filePath("none.mp4"));
    QVERIFY(!nothing.commit(&error));
    QVERIFY2(error.endsWith("none.mp4: nothing was written"), qPrintable(error));
}

QTEST_GUILESS_MAIN(TestExportFile)
#include "tst_export_file.moc"
