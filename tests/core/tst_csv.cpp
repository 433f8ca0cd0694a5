// Tests of the CSV reader used for wrench, configuration, shape and marker files.

#include <QFile>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <string>

#include "ctr/csv.h"

using ctr::CsvError;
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
    // A directory opens on Linux but cannot be read.
    try {
        ctr::readCsvFile(dir.path().toStdString());
        QFAIL("no CsvError thrown");
    } catch (const CsvError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).startsWith(dir.path() + ": cannot "), e.what());
    }
}

QTEST_APPLESS_MAIN(TestCsv)
#include "tst_csv.moc"
