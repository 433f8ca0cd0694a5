// Tests of ctr/file_input.h (issue 8): files from outside are regular files of a bounded size,
// refused at once with the reason otherwise, before a byte is read and without blocking.

#include <QFile>
#include <QTemporaryDir>
#include <QtTest>

#include <chrono>
#include <cstdio>
#include <future>
#include <string>

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "ctr/file_input.h"

using ctr::InputFileError;

namespace {

void writeFile(const QString& path, const QByteArray& bytes) {
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate))
        qFatal("cannot write %s", qPrintable(path));
    f.write(bytes);
}

/// The reason checkInputFile / openInputFile / readInputFile give for `path`, or "ok".
enum class Route { Check, Open, Read };
std::string reasonOf(Route route, const std::string& path, std::uint64_t maxBytes) {
    try {
        switch (route) {
            case Route::Check:
                ctr::checkInputFile(path, maxBytes);
                break;
            case Route::Open:
                ctr::openInputFile(path, maxBytes);
                break;
            case Route::Read:
                ctr::readInputFile(path, maxBytes);
                break;
        }
    } catch (const InputFileError& e) {
        if (e.path() != path) return "wrong path " + e.path();
        if (std::string(e.what()) != path + ": " + e.reason()) return "wrong what()";
        return e.reason();
    }
    return "ok";
}

}  // namespace

Q_DECLARE_METATYPE(std::string)

class TestFileInput : public QObject {
    Q_OBJECT

private slots:
    void regularFile();
    void refused_data();
    void refused();
    void sizeCap_data();
    void sizeCap();
    void fifoNeverBlocks();
    void readKeepsEveryByte();
};

void TestFileInput::regularFile() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("a.json");
    writeFile(path, "0123456789");
    QCOMPARE(ctr::checkInputFile(path.toStdString()), std::uint64_t(10));
    std::uint64_t size = 0;
    const ctr::InputFilePtr file = ctr::openInputFile(path.toStdString(), 10, &size);
    QVERIFY(file);
    QCOMPARE(size, std::uint64_t(10));
    char buffer[16] = {};
    QCOMPARE(std::fread(buffer, 1, sizeof(buffer), file.get()), std::size_t(10));
    QCOMPARE(std::string(buffer), std::string("0123456789"));
    // Through a symlink, and an empty file.
    const QString link = dir.filePath("link.json");
    QVERIFY(QFile::link(path, link));
    QCOMPARE(ctr::readInputFile(link.toStdString()), std::string("0123456789"));
    const QString empty = dir.filePath("empty.json");
    writeFile(empty, "");
    QCOMPARE(ctr::readInputFile(empty.toStdString()), std::string());
}

void TestFileInput::refused_data() {
    QTest::addColumn<QString>("kind");
    QTest::addColumn<std::string>("reason");
    QTest::newRow("missing") << "missing"
                             << std::string("cannot open file: No such file or directory");
    QTest::newRow("dangling symlink")
        << "dangling" << std::string("cannot open file: No such file or directory");
    QTest::newRow("directory") << "directory" << std::string("is a directory, not a regular file");
    QTest::newRow("FIFO") << "fifo" << std::string("is a FIFO (named pipe), not a regular file");
    QTest::newRow("symlink to a FIFO")
        << "fifo link" << std::string("is a FIFO (named pipe), not a regular file");
    QTest::newRow("/dev/zero") << "/dev/zero"
                               << std::string("is a character device, not a regular file");
    QTest::newRow("/dev/null") << "/dev/null"
                               << std::string("is a character device, not a regular file");
    QTest::newRow("socket") << "socket" << std::string("is a socket, not a regular file");
}

void TestFileInput::refused() {
    QFETCH(QString, kind);
    QFETCH(std::string, reason);
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    std::string path = kind.toStdString();
    if (kind == "missing") path = dir.filePath("none.json").toStdString();
    if (kind == "dangling") {
        path = dir.filePath("dangling.json").toStdString();
        QCOMPARE(::symlink(dir.filePath("none").toLocal8Bit().constData(), path.c_str()), 0);
    }
    if (kind == "directory") path = dir.path().toStdString();
    if (kind.startsWith("fifo")) {
        path = dir.filePath("f.fifo").toStdString();
        QCOMPARE(::mkfifo(path.c_str(), 0600), 0);
        if (kind == "fifo link") {
            const std::string link = dir.filePath("f.json").toStdString();
            QCOMPARE(::symlink(path.c_str(), link.c_str()), 0);
            path = link;
        }
    }
    int sock = -1;
    if (kind == "socket") {
        path = dir.filePath("s.sock").toStdString();
        sock = ::socket(AF_UNIX, SOCK_STREAM, 0);
        QVERIFY(sock >= 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        QVERIFY(path.size() < sizeof(address.sun_path));
        std::snprintf(address.sun_path, sizeof(address.sun_path), "%s", path.c_str());
        QCOMPARE(::bind(sock, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
    }
    for (Route route : {Route::Check, Route::Open, Route::Read}) {
        QCOMPARE(reasonOf(route, path, ctr::kMaxDescriptionBytes), reason);
    }
    if (sock >= 0) ::close(sock);
}

void TestFileInput::sizeCap_data() {
    QTest::addColumn<qint64>("size");
    QTest::addColumn<qint64>("maxBytes");
    QTest::addColumn<std::string>("reason");
    constexpr qint64 kMiB = 1 << 20;
    QTest::newRow("16 MiB") << 16 * kMiB << 16 * kMiB << std::string("ok");
    QTest::newRow("16 MiB + 1") << 16 * kMiB + 1 << 16 * kMiB
                                << std::string("16777217 bytes, more than the 16 MiB limit");
    QTest::newRow("17 MiB") << 17 * kMiB << 16 * kMiB
                            << std::string("17825792 bytes, more than the 16 MiB limit");
    QTest::newRow("11 of 10 bytes")
        << qint64(11) << qint64(10) << std::string("11 bytes, more than the 10 bytes limit");
    QTest::newRow("10 GB, sparse") << qint64(10'000'000'000) << 16 * kMiB
                                   << std::string("10000000000 bytes, more than the 16 MiB limit");
}

void TestFileInput::sizeCap() {
    QFETCH(qint64, size);
    QFETCH(qint64, maxBytes);
    QFETCH(std::string, reason);
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("big.json");
    QFile f(path);
    QVERIFY(f.open(QIODevice::WriteOnly));
    QVERIFY(f.resize(size));  // sparse: instant, and no disk used
    f.close();
    const auto max = static_cast<std::uint64_t>(maxBytes);
    for (Route route : {Route::Check, Route::Open}) {
        QCOMPARE(reasonOf(route, path.toStdString(), max), reason);
    }
    if (reason != "ok") {
        // Refused from the size alone: without read permission the reason is the same (the
        // file is not opened; as root it could be, and still is not read).
        QVERIFY(f.setPermissions(QFileDevice::WriteOwner));
        QCOMPARE(reasonOf(Route::Read, path.toStdString(), max), reason);
    } else {
        QCOMPARE(ctr::readInputFile(path.toStdString(), max).size(),
                 static_cast<std::size_t>(size));
    }
}

void TestFileInput::fifoNeverBlocks() {
    // A FIFO with no writer: opening it for reading would wait for ever. Each route returns at
    // once; should one block, the write end is opened so that the test still ends.
    QTemporaryDir dir;
    const std::string fifo = dir.filePath("w.fifo").toStdString();
    QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
    for (Route route : {Route::Check, Route::Open, Route::Read}) {
        std::string reason;
        auto done = std::async(std::launch::async, [&] { reason = reasonOf(route, fifo, 100); });
        if (done.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
            const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
            if (fd >= 0) ::close(fd);
            done.wait();
            QFAIL("blocked on a FIFO");
        }
        QCOMPARE(reason, std::string("is a FIFO (named pipe), not a regular file"));
    }
}

void TestFileInput::readKeepsEveryByte() {
    // NUL bytes, a CR, bytes >= 0x80, and more than one 64 KiB read: returned exactly.
    QTemporaryDir dir;
    const QString path = dir.filePath("bytes.bin");
    QByteArray bytes;
    for (int i = 0; i < 200000; ++i) bytes += static_cast<char>((i * 7) & 0xff);
    writeFile(path, bytes);
    const std::string text = ctr::readInputFile(path.toStdString());
    QCOMPARE(text.size(), std::size_t(200000));
    QVERIFY(text == std::string(bytes.constData(), static_cast<std::size_t>(bytes.size())));
}

QTEST_APPLESS_MAIN(TestFileInput)
#include "tst_file_input.moc"
