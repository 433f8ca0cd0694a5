// Tests of the CSV reader used for wrench, configuration, shape and marker files.

#include <QFile>
#include <QTemporaryDir>
#include <QtTest>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <future>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ctr/csv.h"

using ctr::CsvError;
using ctr::CsvReader;
using ctr::CsvTable;

namespace {

/// The message of the CsvError that parsing `text` throws, or an empty string if none.
QString parseError(const QByteArray& text, const std::string& source = "csv") {
    try {
        ctr::parseCsv(text.toStdString(), source);
    } catch (const CsvError& e) {
        return QString::fromUtf8(e.what());
    }
    return {};
}

void writeFile(const QString& path, const QByteArray& bytes) {
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate))
        qFatal("cannot write %s", qPrintable(path));
    if (f.write(bytes) != bytes.size()) qFatal("short write to %s", qPrintable(path));
}

/// Every row CsvReader gives for `path`, with the line number of each.
struct ReadResult {
    std::vector<std::string> header;
    std::vector<std::vector<double>> rows;
    std::vector<std::size_t> lines;
    QString error;  ///< what() of the CsvError thrown, if any
};

ReadResult readAll(const std::string& path, bool allowStdin = false) {
    ReadResult out;
    try {
        CsvReader reader(path, allowStdin);
        out.header = reader.header();
        std::vector<double> row;
        while (reader.next(row)) {
            out.rows.push_back(row);
            out.lines.push_back(reader.line());
        }
    } catch (const CsvError& e) {
        out.error = QString::fromUtf8(e.what());
    }
    return out;
}

/// Equal cell by cell, NaN equal to NaN and the sign of zero compared.
bool sameRows(const std::vector<std::vector<double>>& a,
              const std::vector<std::vector<double>>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t r = 0; r < a.size(); ++r) {
        if (a[r].size() != b[r].size()) return false;
        for (std::size_t c = 0; c < a[r].size(); ++c) {
            const double x = a[r][c], y = b[r][c];
            if (std::isnan(x) != std::isnan(y)) return false;
            if (!std::isnan(x) && (x != y || std::signbit(x) != std::signbit(y))) return false;
        }
    }
    return true;
}

/// Runs `read` on its own thread and waits at most 5 s; if it is still running (blocked on the
/// FIFO at `fifo`), opens and closes the FIFO's write end so that it ends, and returns false.
template <class F>
bool returnsPromptly(F read, const std::string& fifo) {
    auto done = std::async(std::launch::async, read);
    if (done.wait_for(std::chrono::seconds(5)) == std::future_status::ready) return true;
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    done.wait();
    return false;
}

bool hasControlBytes(const QString& text) {
    for (const QChar c : text) {
        if (c.unicode() < 0x20 || c.unicode() == 0x7f) return true;
    }
    return false;
}

}  // namespace

class TestCsv : public QObject {
    Q_OBJECT

private slots:
    void parseGood();
    void emptyCellIsNan();
    void lineEndings_data();
    void lineEndings();
    void blankLinesKeepLineNumbers();
    void badCell_data();
    void badCell();
    void wrongCellCount_data();
    void wrongCellCount();
    void badHeader_data();
    void badHeader();
    void missingColumn();
    void readFile();
    void missingFile();

    // Issue 8: CsvReader, file input, excerpts, no quadratic work.
    void readerSameAsParse_data();
    void readerSameAsParse();
    void readerLineNumbers();
    void readerErrors_data();
    void readerErrors();
    void readerLongLines();
    void readerColumn();
    void readerStdin();
    void readerManyRows();
    void inputFiles_data();
    void inputFiles();
    void noSizeCap();
    void excerpts_data();
    void excerpts();
    void manyColumns();
};

void TestCsv::parseGood() {
    const CsvTable t = ctr::parseCsv(" t , fx,fy ,fz\n0,1,2,3\n0.5, -3e-2 ,4.25,+1\n1e-3,0,-0,7\n");
    QCOMPARE(t.header, (std::vector<std::string>{"t", "fx", "fy", "fz"}));
    QCOMPARE(t.rows.size(), std::size_t(3));
    // Exact: every value here has an exact or correctly rounded double that strtod also gives.
    QVERIFY(t.rows[0] == (std::vector<double>{0, 1, 2, 3}));
    QVERIFY(t.rows[1] == (std::vector<double>{0.5, -3e-2, 4.25, 1}));
    QVERIFY(t.rows[2] == (std::vector<double>{1e-3, 0, 0, 7}));
    QVERIFY(std::signbit(t.rows[2][2]));  // "-0" stays a negative zero
    QCOMPARE(t.column("t"), 0);
    QCOMPARE(t.column("fz"), 3);
    // 17 significant digits come back bit for bit.
    const CsvTable p = ctr::parseCsv("x\n0.30000000000000004\n");
    QCOMPARE(p.rows[0][0], 0.1 + 0.2);
    QVERIFY(p.rows[0][0] != 0.3);
}

void TestCsv::emptyCellIsNan() {
    const CsvTable t = ctr::parseCsv("t,marker,x,y,z\n0,1,,0.2,\n0.1,2, ,,0.5\n,3,0,0,0\n");
    QCOMPARE(t.rows.size(), std::size_t(3));
    QCOMPARE(t.rows[0][1], 1.0);
    QVERIFY(std::isnan(t.rows[0][2]));
    QCOMPARE(t.rows[0][3], 0.2);
    QVERIFY(std::isnan(t.rows[0][4]));  // trailing empty cell
    QVERIFY(std::isnan(t.rows[1][2]));  // a cell of spaces is empty
    QVERIFY(std::isnan(t.rows[1][3]));
    QVERIFY(std::isnan(t.rows[2][0]));  // leading empty cell
    QCOMPARE(t.rows[2][1], 3.0);
}

void TestCsv::lineEndings_data() {
    QTest::addColumn<QByteArray>("text");
    QTest::newRow("LF") << QByteArray("t,x\n1,2\n3,4\n");
    QTest::newRow("CRLF") << QByteArray("t,x\r\n1,2\r\n3,4\r\n");
    QTest::newRow("no final newline") << QByteArray("t,x\n1,2\n3,4");
    QTest::newRow("CRLF no final newline") << QByteArray("t,x\r\n1,2\r\n3,4");
    QTest::newRow("UTF-8 BOM") << QByteArray("\xEF\xBB\xBFt,x\r\n1,2\r\n3,4\r\n");
}

void TestCsv::lineEndings() {
    QFETCH(QByteArray, text);
    const CsvTable t = ctr::parseCsv(text.toStdString());
    QCOMPARE(t.header, (std::vector<std::string>{"t", "x"}));  // no "x\r", no BOM in "t"
    QCOMPARE(t.rows.size(), std::size_t(2));
    QVERIFY(t.rows[0] == (std::vector<double>{1, 2}));
    QVERIFY(t.rows[1] == (std::vector<double>{3, 4}));
}

void TestCsv::blankLinesKeepLineNumbers() {
    const CsvTable t = ctr::parseCsv("\nt,x\n\n1,2\n   \n\r\n3,4\n\n");
    QCOMPARE(t.rows.size(), std::size_t(2));
    QVERIFY(t.rows[1] == (std::vector<double>{3, 4}));
    // Line 5 counted across the blank lines (1 and 3 blank, 2 header, 4 data).
    const QString message = parseError("\nt,x\n\n1,2\nz,4\n", "w.csv");
    QVERIFY2(message.startsWith("w.csv:5: "), qPrintable(message));
}

void TestCsv::badCell_data() {
    QTest::addColumn<QByteArray>("cell");
    QTest::addColumn<QString>("reason");
    QTest::newRow("word") << QByteArray("abc") << "not a number";
    QTest::newRow("nan") << QByteArray("nan") << "not a number";
    QTest::newRow("NaN") << QByteArray("NaN") << "not a number";
    QTest::newRow("inf") << QByteArray("inf") << "not a number";
    QTest::newRow("-infinity") << QByteArray("-infinity") << "not a number";
    QTest::newRow("two points") << QByteArray("1.2.3") << "not a number";
    QTest::newRow("unit") << QByteArray("5mm") << "not a number";
    QTest::newRow("inner space") << QByteArray("1 2") << "not a number";
    QTest::newRow("hex") << QByteArray("0x10") << "not a number";
    QTest::newRow("double sign") << QByteArray("+-1") << "not a number";
    QTest::newRow("lone sign") << QByteArray("-") << "not a number";
    QTest::newRow("quoted") << QByteArray("\"1\"") << "not a number";
    QTest::newRow("overflow") << QByteArray("1e400") << "out of range";
}

void TestCsv::badCell() {
    QFETCH(QByteArray, cell);
    QFETCH(QString, reason);
    const QString message = parseError("t,fx,fy\n0,1,2\n0.1," + cell + ",2\n", "wrench.csv");
    // Line 3, the column by name and number, the reason and the offending text.
    QVERIFY2(message.startsWith("wrench.csv:3: column 'fx' (2): "), qPrintable(message));
    QVERIFY2(message.contains(reason), qPrintable(message));
    QVERIFY2(message.contains("'" + QString::fromUtf8(cell) + "'"), qPrintable(message));
}

void TestCsv::wrongCellCount_data() {
    QTest::addColumn<QByteArray>("text");
    QTest::addColumn<QString>("message");
    QTest::newRow("too few") << QByteArray("t,x,y\n1,2,3\n4,5\n")
                             << "csv:3: expected 3 cells, got 2";
    QTest::newRow("too many") << QByteArray("t,x,y\n1,2,3,4\n") << "csv:2: expected 3 cells, got 4";
    QTest::newRow("trailing comma")
        << QByteArray("t,x\n1,2,\n") << "csv:2: expected 2 cells, got 3";
    QTest::newRow("one cell") << QByteArray("t,x\r\n1,2\r\n7\r\n")
                              << "csv:3: expected 2 cells, got 1";
}

void TestCsv::wrongCellCount() {
    QFETCH(QByteArray, text);
    QFETCH(QString, message);
    QCOMPARE(parseError(text), message);
}

void TestCsv::badHeader_data() {
    QTest::addColumn<QByteArray>("text");
    QTest::addColumn<QString>("message");
    QTest::newRow("empty text") << QByteArray("") << "csv: no header row (the file is empty)";
    QTest::newRow("only blank lines")
        << QByteArray("\n \r\n") << "csv: no header row (the file is empty)";
    QTest::newRow("empty name") << QByteArray("t,,x\n1,2,3\n")
                                << "csv:1: empty column name (column 2)";
    QTest::newRow("duplicate name") << QByteArray("t,x,x\n") << "csv:1: duplicate column 'x'";
}

void TestCsv::badHeader() {
    QFETCH(QByteArray, text);
    QFETCH(QString, message);
    QCOMPARE(parseError(text), message);
}

void TestCsv::missingColumn() {
    const CsvTable t = ctr::parseCsv("t,x\n");
    QVERIFY(t.rows.empty());
    try {
        t.column("y", "shape.csv");
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        QCOMPARE(std::string(e.what()), std::string("shape.csv: no column 'y'"));
    }
}

void TestCsv::readFile() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath(QStringLiteral("config.csv"));
    QFile file(path);
    QVERIFY(file.open(QIODevice::WriteOnly));
    file.write("t,alpha_1,beta_1\r\n0,0.5,-0.01\r\n0.01,,-0.02\r\n0.02,x,0\r\n");
    file.close();
    try {
        ctr::readCsvFile(path.toStdString());
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        // The file's path is the source of every message.
        QCOMPARE(QString::fromUtf8(e.what()),
                 path + QStringLiteral(":4: column 'alpha_1' (2): not a number: 'x'"));
    }

    QVERIFY(file.open(QIODevice::WriteOnly | QIODevice::Truncate));
    file.write("t,alpha_1,beta_1\r\n0,0.5,-0.01\r\n0.01,,-0.02\r\n");
    file.close();
    const CsvTable t = ctr::readCsvFile(path.toStdString());
    QCOMPARE(t.rows.size(), std::size_t(2));
    QCOMPARE(t.column("beta_1"), 2);
    QCOMPARE(t.rows[1][2], -0.02);
    QVERIFY(std::isnan(t.rows[1][1]));
}

void TestCsv::missingFile() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const std::string path = dir.filePath(QStringLiteral("absent/none.csv")).toStdString();
    try {
        ctr::readCsvFile(path);
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        const QString message = QString::fromUtf8(e.what());
        QVERIFY2(message.startsWith(QString::fromStdString(path) + ": cannot open file: "),
                 qPrintable(message));
        QVERIFY2(message.contains("No such file"), qPrintable(message));
    }
    // A directory is refused before it is opened (issue 8; it used to fail on the read).
    try {
        ctr::readCsvFile(dir.path().toStdString());
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        QCOMPARE(QString::fromUtf8(e.what()), dir.path() + ": is a directory, not a regular file");
    }
}

// ---- Issue 8 ---------------------------------------------------------------------------------

void TestCsv::readerSameAsParse_data() {
    QTest::addColumn<QByteArray>("text");
    QTest::newRow("LF") << QByteArray("t,x\n1,2\n3,4\n");
    QTest::newRow("CRLF, no final newline") << QByteArray("t,x\r\n1,2\r\n3,4");
    QTest::newRow("BOM") << QByteArray("\xEF\xBB\xBFt,x\r\n1,2\r\n");
    QTest::newRow("BOM alone on line 1") << QByteArray("\xEF\xBB\xBF\nt,x\n1,2\n");
    QTest::newRow("blank lines") << QByteArray("\nt,x\n\n1,2\n   \n\r\n3,4\n\n\t\n");
    QTest::newRow("empty cells, signs, spaces")
        << QByteArray("t,marker,x,y,z\n0,1,,0.2,\n0.1,2, ,,0.5\n,3,-0,+1, 7 \n");
    QTest::newRow("17 digits") << QByteArray(
        "x\n0.30000000000000004\n-1e-300\n1.7976931348623157e308\n");
    QTest::newRow("header only") << QByteArray("t,fx,fy,fz,mx,my,mz\n");
    QTest::newRow("lone CR at end") << QByteArray("t,x\n1,2\n\r");
    // Lines that straddle the reader's 64 KiB chunks, a CRLF split between two of them.
    QByteArray straddle = "t,x\n";
    for (int i = 0; i < 40; ++i) {
        straddle += QByteArray(1000 + 4099 * i, ' ') + QByteArray::number(i) + ", " +
                    QByteArray::number(i * 0.25) + "\r\n";
    }
    QTest::newRow("long lines across chunks") << straddle;
    QByteArray crlfSplit = "t\n";
    crlfSplit += QByteArray(65536 - 2 - 2, ' ') + "1\r";  // the CR is the chunk's last byte
    crlfSplit += "\n2\n";
    QTest::newRow("CRLF split between chunks") << crlfSplit;
}

void TestCsv::readerSameAsParse() {
    QFETCH(QByteArray, text);
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("same.csv");
    writeFile(path, text);
    const CsvTable table = ctr::parseCsv(text.toStdString(), "p");
    const ReadResult read = readAll(path.toStdString());
    QVERIFY2(read.error.isEmpty(), qPrintable(read.error));
    QCOMPARE(read.header, table.header);
    QVERIFY(sameRows(read.rows, table.rows));
    // readCsvFile goes through the reader too.
    const CsvTable file = ctr::readCsvFile(path.toStdString());
    QCOMPARE(file.header, table.header);
    QVERIFY(sameRows(file.rows, table.rows));
}

void TestCsv::readerLineNumbers() {
    QTemporaryDir dir;
    const QString path = dir.filePath("lines.csv");
    // Lines: 1 blank, 2 header, 3 blank, 4 row, 5 spaces, 6 CR only, 7 row, 8 blank, 9 row
    // without a line end.
    writeFile(path, "\nt,x\r\n\n1,2\n   \n\r\n3,4\n\n5,6");
    CsvReader reader(path.toStdString());
    QCOMPARE(reader.source(), path.toStdString());
    QCOMPARE(reader.line(), std::size_t(2));  // the header's, before any row
    std::vector<double> row;
    std::vector<std::size_t> lines;
    const double* storage = nullptr;
    while (reader.next(row)) {
        lines.push_back(reader.line());
        // Resized once, then reused: no allocation per row.
        if (!storage) storage = row.data();
        QCOMPARE(row.data(), storage);
    }
    QCOMPARE(lines, (std::vector<std::size_t>{4, 7, 9}));
    QVERIFY(row == (std::vector<double>{5, 6}));
    QVERIFY(!reader.next(row));  // stays at the end
    QCOMPARE(reader.line(), std::size_t(9));
}

void TestCsv::readerErrors_data() {
    QTest::addColumn<QByteArray>("text");
    QTest::addColumn<QString>("message");  // after "<path>"
    QTest::newRow("empty file") << QByteArray("") << ": no header row (the file is empty)";
    QTest::newRow("blank file") << QByteArray("\n \r\n\t") << ": no header row (the file is empty)";
    QTest::newRow("empty name") << QByteArray("\nt,,x\n1,2,3\n")
                                << ":2: empty column name (column 2)";
    QTest::newRow("duplicate name") << QByteArray("t,x,x\n") << ":1: duplicate column 'x'";
    QTest::newRow("too few") << QByteArray("t,x,y\n1,2,3\n\n4,5\n")
                             << ":4: expected 3 cells, got 2";
    QTest::newRow("too many, bad cell")
        << QByteArray("t,x\n1,abc,3\n") << ":2: expected 2 cells, got 3";
    QTest::newRow("nan") << QByteArray("t,fx\r\n0,1\r\n0.1,nan\r\n")
                         << ":3: column 'fx' (2): not a number: 'nan'";
    QTest::newRow("inf") << QByteArray("t,fx\n0,-inf\n")
                         << ":2: column 'fx' (2): not a number: '-inf'";
    QTest::newRow("overflow") << QByteArray("t,fx\n1e400,0\n")
                              << ":2: column 't' (1): number out of range: '1e400'";
    QTest::newRow("after good rows")
        << QByteArray("t,x\n1,2\n3,4\n5,x6\n") << ":4: column 'x' (2): not a number: 'x6'";
}

void TestCsv::readerErrors() {
    QFETCH(QByteArray, text);
    QFETCH(QString, message);
    QTemporaryDir dir;
    const QString path = dir.filePath("bad.csv");
    writeFile(path, text);
    // The same message as parseCsv's, with the path as the source.
    QCOMPARE(parseError(text, path.toStdString()), path + message);
    QCOMPARE(readAll(path.toStdString()).error, path + message);
    try {
        ctr::readCsvFile(path.toStdString());
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        QCOMPARE(QString::fromUtf8(e.what()), path + message);
    }
}

void TestCsv::readerLongLines() {
    QTemporaryDir dir;
    const QString path = dir.filePath("long.csv");
    constexpr auto kMax = static_cast<qsizetype>(ctr::kMaxCsvLineBytes);
    // A line of exactly 1 MiB (padding spaces, then a number) is read; its CRLF is not counted.
    writeFile(path, "t\n" + QByteArray(kMax - 1, ' ') + "7\r\n8\n");
    ReadResult read = readAll(path.toStdString());
    QVERIFY2(read.error.isEmpty(), qPrintable(read.error));
    QVERIFY(read.rows == (std::vector<std::vector<double>>{{7}, {8}}));
    QCOMPARE(read.lines, (std::vector<std::size_t>{2, 3}));
    // One byte more is an error naming the line, with or without a line end after it.
    const QString tooLong = path +
                            ":3: line longer than 1048576 bytes (the reader's limit, "
                            "which keeps its memory bounded)";
    writeFile(path, "t\n1\n" + QByteArray(kMax, ' ') + "7\n8\n");
    QCOMPARE(readAll(path.toStdString()).error, tooLong);
    writeFile(path, "t\n1\n" + QByteArray(kMax + 1, '9'));
    QCOMPARE(readAll(path.toStdString()).error, tooLong);
    // A 64 MiB line without a newline is refused after 1 MiB, not read whole (bounded memory):
    // the message comes as soon as the limit is passed.
    writeFile(path, "t\n" + QByteArray(64 << 20, '1'));
    QCOMPARE(readAll(path.toStdString()).error,
             path +
                 ":2: line longer than 1048576 bytes (the reader's limit, which keeps its "
                 "memory bounded)");
    // parseCsv holds the text already and has no such limit.
    QCOMPARE(ctr::parseCsv("t\n" + std::string(ctr::kMaxCsvLineBytes + 1, ' ') + "7\n").rows[0][0],
             7.0);
}

void TestCsv::readerColumn() {
    QTemporaryDir dir;
    const QString path = dir.filePath("w.csv");
    writeFile(path, "t,fx,fy,fz,mx,my,mz,seq\n");
    CsvReader reader(path.toStdString());
    QCOMPARE(reader.column("t"), 0);
    QCOMPARE(reader.column("mz"), 6);
    QCOMPARE(reader.column("seq"), 7);
    try {
        reader.column("flags");
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        QCOMPARE(QString::fromUtf8(e.what()), path + ": no column 'flags'");
    }
    std::vector<double> row;
    QVERIFY(!reader.next(row));
    QVERIFY(row.empty());  // untouched when there is no row
}

void TestCsv::readerStdin() {
    // Without allowStdin, "-" is a file of that name (none here).
    QTemporaryDir dir;
    QVERIFY(QDir::setCurrent(dir.path()));
    QCOMPARE(readAll("-").error, QStringLiteral("-: cannot open file: No such file or directory"));

    // With it, standard input: a temporary file put on fd 0 for the test.
    const QString path = dir.filePath("stdin.csv");
    writeFile(path, "t,x\n0,1\n\n0.5,\n");
    const int saved = ::dup(STDIN_FILENO);
    const int fd = ::open(path.toLocal8Bit().constData(), O_RDONLY);
    QVERIFY(saved >= 0 && fd >= 0);
    QCOMPARE(::dup2(fd, STDIN_FILENO), STDIN_FILENO);
    ::close(fd);
    std::clearerr(stdin);
    const ReadResult read = readAll("-", true);
    const bool stdinOpen = ::fcntl(STDIN_FILENO, F_GETFD) >= 0;  // not closed by the reader
    ::dup2(saved, STDIN_FILENO);
    ::close(saved);
    std::clearerr(stdin);
    QVERIFY2(read.error.isEmpty(), qPrintable(read.error));
    QCOMPARE(read.header, (std::vector<std::string>{"t", "x"}));
    QCOMPARE(read.rows.size(), std::size_t(2));
    QCOMPARE(read.rows[1][0], 0.5);
    QVERIFY(std::isnan(read.rows[1][1]));
    QCOMPARE(read.lines, (std::vector<std::size_t>{2, 4}));
    QVERIFY(stdinOpen);
}

void TestCsv::readerManyRows() {
    // 2 M rows of a wrench stream (t,fx..mz), read row by row and checked exactly.
    constexpr int kRows = 2'000'000;
    QTemporaryDir dir;
    const QString path = dir.filePath("wrench.csv");
    {
        std::FILE* f = std::fopen(path.toLocal8Bit().constData(), "wb");
        QVERIFY(f);
        std::fputs("t,fx,fy,fz,mx,my,mz\n", f);
        for (int i = 0; i < kRows; ++i) {
            // Values exact in binary (multiples of 1/1024 and small integers).
            std::fprintf(f, "%d.%03d,%d,-%d,0.5,,%.10g,%d\r\n", i / 1000, i % 1000, i % 97, i % 13,
                         (i % 1024) / 1024.0, i);
        }
        QCOMPARE(std::fclose(f), 0);
    }
    CsvReader reader(path.toStdString());
    QCOMPARE(reader.column("mz"), 6);
    std::vector<double> row;
    int count = 0;
    int wrong = 0;
    while (reader.next(row)) {
        const int i = count++;
        const bool ok = row[0] == i / 1000 + (i % 1000) / 1000.0 ||
                        std::abs(row[0] - (i / 1000 + (i % 1000) / 1000.0)) <= 1e-12 * (1 + row[0]);
        if (!ok || row[1] != i % 97 || row[2] != -(i % 13) || row[3] != 0.5 ||
            !std::isnan(row[4]) || row[5] != (i % 1024) / 1024.0 || row[6] != i ||
            reader.line() != static_cast<std::size_t>(i) + 2) {
            ++wrong;
        }
    }
    QCOMPARE(count, kRows);
    QCOMPARE(wrong, 0);
    QCOMPARE(reader.line(), std::size_t(kRows) + 1);
}

void TestCsv::inputFiles_data() {
    QTest::addColumn<QString>("kind");
    QTest::addColumn<QString>("reason");
    QTest::newRow("FIFO") << "fifo"
                          << "is a FIFO (named pipe), not a regular file";
    QTest::newRow("symlink to a FIFO") << "link"
                                       << "is a FIFO (named pipe), not a regular file";
    QTest::newRow("/dev/zero") << "/dev/zero"
                               << "is a character device, not a regular file";
    QTest::newRow("directory") << "directory"
                               << "is a directory, not a regular file";
}

void TestCsv::inputFiles() {
    QFETCH(QString, kind);
    QFETCH(QString, reason);
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const std::string fifo = dir.filePath("w.fifo").toStdString();
    QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
    std::string path = kind.toStdString();
    if (kind == "fifo") path = fifo;
    if (kind == "directory") path = dir.path().toStdString();
    if (kind == "link") {
        path = dir.filePath("w.csv").toStdString();
        QCOMPARE(::symlink(fifo.c_str(), path.c_str()), 0);
    }
    const QString expected = QString::fromStdString(path) + ": " + reason;
    // Both routes, each refused at once: a FIFO read would wait for a writer, /dev/zero never
    // ends. allowStdin changes nothing for a path other than "-".
    QString reader, table;
    QVERIFY2(returnsPromptly([&] { reader = readAll(path, true).error; }, fifo),
             "CsvReader blocked");
    QVERIFY2(returnsPromptly(
                 [&] {
                     try {
                         ctr::readCsvFile(path);
                     } catch (const CsvError& e) {
                         table = QString::fromUtf8(e.what());
                     }
                 },
                 fifo),
             "readCsvFile blocked");
    QCOMPARE(reader, expected);
    QCOMPARE(table, expected);
}

void TestCsv::noSizeCap() {
    // Streams are streamed: a CSV of 16 MiB + 1 byte (where a robot file stops) is read. Rows of
    // 1024 bytes (padding spaces, a number, LF); the last one shorter.
    QTemporaryDir dir;
    const QString path = dir.filePath("big.csv");
    constexpr qint64 kSize = (qint64{16} << 20) + 1;
    QByteArray text = "t\n";
    int rows = 0;
    while (text.size() < kSize) {
        const qint64 left = kSize - text.size();
        const qint64 length = std::min<qint64>(1024, left);
        const QByteArray number = QByteArray::number(rows % 10);
        text += QByteArray(static_cast<qsizetype>(length - 1 - number.size()), ' ') + number + "\n";
        ++rows;
    }
    writeFile(path, text);
    QCOMPARE(QFileInfo(path).size(), kSize);
    CsvReader reader(path.toStdString());
    std::vector<double> row;
    int count = 0;
    double sum = 0;
    while (reader.next(row)) {
        sum += row[0];
        ++count;
    }
    QCOMPARE(count, rows);
    double expectedSum = 0;
    for (int i = 0; i < rows; ++i) expectedSum += i % 10;
    QCOMPARE(sum, expectedSum);
}

void TestCsv::excerpts_data() {
    QTest::addColumn<QByteArray>("text");
    QTest::addColumn<QString>("message");  // exact
    // A 131 KB cell: the message quotes 40 bytes of it and its size, not the cell.
    QTest::newRow("131 KB cell")
        << "t,fx\n0," + QByteArray(131072, '7') + "x\n"
        << "csv:2: column 'fx' (2): not a number: '7777777777777777777777777777777777777777'"
           "... (131073 bytes)";
    // ESC and NUL bytes are shown escaped, never raw (an ESC sequence would repaint the terminal).
    QTest::newRow("ESC and NUL in a cell")
        << QByteArray("t,fx\n0,1\x1b[2J\0x\n", 16)
        << "csv:2: column 'fx' (2): not a number: '1\\x1b[2J\\x00x'";
    QTest::newRow("ESC in a column name") << QByteArray("t,f\x1b[31mx\n0,a\n")
                                          << "csv:2: column 'f\\x1b[31mx' (2): not a number: 'a'";
    QTest::newRow("duplicate 131 KB name")
        << "t," + QByteArray(131072, 'n') + ",x," + QByteArray(131072, 'n') + "\n"
        << "csv:1: duplicate column 'nnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnn'... (131072 bytes)";
    QTest::newRow("duplicate name with NUL")
        << QByteArray("a\0b,a\0b\n", 8) << "csv:1: duplicate column 'a\\x00b'";
}

void TestCsv::excerpts() {
    QFETCH(QByteArray, text);
    QFETCH(QString, message);
    const QString error = parseError(text);
    QCOMPARE(error, message);
    QVERIFY(!hasControlBytes(error));
    // The reader says the same, with its path.
    QTemporaryDir dir;
    const QString path = dir.filePath("x.csv");
    writeFile(path, text);
    QCOMPARE(readAll(path.toStdString()).error, path + message.mid(3));
    // A column name asked for is quoted the same way.
    const CsvTable t = ctr::parseCsv("t\n");
    try {
        t.column(std::string("m\x1b", 2) + std::string(100, 'z'), "c.csv");
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        QCOMPARE(std::string(e.what()),
                 "c.csv: no column 'm\\x1b" + std::string(38, 'z') + "'... (102 bytes)");
    }
}

void TestCsv::manyColumns() {
    // 200k distinct columns (once 36 s for the duplicate check; the time is bench_parsers).
    constexpr int kColumns = 200000;
    QByteArray header;
    for (int i = 0; i < kColumns; ++i) header += (i ? ",c" : "c") + QByteArray::number(i);
    const CsvTable t = ctr::parseCsv((header + "\n").toStdString());
    QCOMPARE(t.header.size(), std::size_t(kColumns));
    QCOMPARE(t.header.back(), std::string("c199999"));
    QCOMPARE(t.column("c123456"), 123456);
    // One more at the end, equal to one in the middle: found and named.
    QCOMPARE(parseError(header + ",c100000\n"),
             QStringLiteral("csv:1: duplicate column 'c100000'"));
}

QTEST_APPLESS_MAIN(TestCsv)
#include "tst_csv.moc"
