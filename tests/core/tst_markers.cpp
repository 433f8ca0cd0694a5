// Tracked marker files (issue 11, "Markers"): OptiTrack Motive CSV exports written here in
// Motive's layout (format 1.23), in millimetres and in metres, with occlusions, reordered
// columns and Rigid Body blocks mixed in; the plain t,marker,x,y,z CSV read, written and read
// back; bad files named with file and line, strictly and tolerantly.
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ctr/markers.h"

using namespace ctr;

namespace {

/// One column of a Motive export after Frame and Time.
struct Col {
    std::string type, name, component, axis;
};

/// A CSV cell as Motive writes it: quoted when it holds a comma or a quote.
std::string cell(const std::string& text) {
    if (text.find_first_of(",\"") == std::string::npos) return text;
    std::string out = "\"";
    for (char c : text) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + "\"";
}

/// A Motive 1.23 export: the metadata row, a blank row, Type/Name/ID/component/axis rows, then
/// `rows` (each the cells after Frame and Time, written as they are; t[i] the times).
std::string motiveText(const std::string& units, const std::vector<Col>& cols,
                       const std::vector<double>& t, const std::vector<std::vector<std::string>>& rows,
                       const std::string& version = "1.23") {
    std::string s = "Format Version," + version +
                    ",Take Name,\"Take, 2026-12-15\",Take Notes,,Capture Frame Rate,120.000000,"
                    "Export Frame Rate,120.000000,Capture Start Time,2026-12-15 12.00.00.000 PM,"
                    "Total Frames in Take," +
                    std::to_string(t.size()) + ",Rotation Type,Quaternion,Length Units," + units +
                    ",Coordinate Space,Global\n\n";
    std::string type = ",Type", name = ",Name", id = ",ID", comp = ",", axis = "Frame,Time (Seconds)";
    for (std::size_t i = 0; i < cols.size(); ++i) {
        type += "," + cols[i].type;
        name += "," + cell(cols[i].name);
        id += "," + std::to_string(1000 + i / 3);
        comp += "," + cols[i].component;
        axis += "," + cols[i].axis;
    }
    s += type + "\n" + name + "\n" + id + "\n" + comp + "\n" + axis + "\n";
    for (std::size_t f = 0; f < rows.size(); ++f) {
        char time[32];
        std::snprintf(time, sizeof time, "%.6f", t[f]);
        s += std::to_string(f) + "," + time;
        for (const std::string& c : rows[f]) s += "," + c;
        s += "\n";
    }
    return s;
}

/// The value the test files hold for marker k, frame f, axis a, in millimetres (exact in binary:
/// a multiple of 1/8).
double valueMm(int k, int f, int a) { return 100.0 * k + 10.0 * f + a + 0.125; }

std::string fixed(double v, int digits) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

/// The standard scene: a Rigid Body (rotation, position, mean marker error), a Rigid Body
/// Marker that is also a Marker, a marker whose name has a comma, one with its axes in the
/// order Z, X, Y, and an unlabelled marker last. Markers 0..3 of the result (in column order):
/// "RB1:Marker1", "tip, robot" (read as "tip_ robot"), "m2", "Unlabeled 1000"; the Rigid Body
/// Marker holds marker index 9's values. Frames 0..3 at 120 Hz. Occlusions: frame 1
/// RB1:Marker1 wholly blank; frame 2 "tip, robot" Y blank only; frame 3 the row ends after
/// m2 (the unlabelled marker's cells absent).
std::string scene(const std::string& units, bool metres) {
    std::vector<Col> cols;
    for (const char* a : {"X", "Y", "Z", "W"}) cols.push_back({"Rigid Body", "RB1", "Rotation", a});
    for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Rigid Body", "RB1", "Position", a});
    cols.push_back({"Rigid Body", "RB1", "Mean Marker Error", ""});
    for (const char* a : {"X", "Y", "Z"})
        cols.push_back({"Rigid Body Marker", "RB1:Marker1", "Position", a});
    cols.push_back({"Rigid Body Marker", "RB1:Marker1", "Marker Quality", ""});
    for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Marker", "RB1:Marker1", "Position", a});
    for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Marker", "tip, robot", "Position", a});
    for (const char* a : {"Z", "X", "Y"}) cols.push_back({"Marker", "m2", "Position", a});
    for (const char* a : {"X", "Y", "Z"}) cols.push_back({"Marker", "Unlabeled 1000", "Position", a});

    const auto v = [&](int k, int f, int a) {
        return metres ? fixed(valueMm(k, f, a) / 1000, 9) : fixed(valueMm(k, f, a), 6);
    };
    std::vector<double> t;
    std::vector<std::vector<std::string>> rows;
    for (int f = 0; f < 4; ++f) {
        t.push_back(f / 120.0);
        std::vector<std::string> r;
        for (int i = 0; i < 4; ++i) r.push_back(fixed(0.5 + i * 0.1, 6));   // rotation
        for (int a = 0; a < 3; ++a) r.push_back(v(8, f, a));               // rigid body
        r.push_back(fixed(0.0001, 6));                                      // mean error
        for (int a = 0; a < 3; ++a) r.push_back(v(9, f, a));               // rigid body marker
        r.push_back("1.000000");                                            // quality
        for (int a = 0; a < 3; ++a) r.push_back(f == 1 ? "" : v(0, f, a));  // RB1:Marker1
        for (int a = 0; a < 3; ++a) r.push_back(f == 2 && a == 1 ? "" : v(1, f, a));
        for (int a : {2, 0, 1}) r.push_back(v(2, f, a));                    // m2: Z, X, Y
        if (f != 3)
            for (int a = 0; a < 3; ++a) r.push_back(v(3, f, a));
        rows.push_back(r);
    }
    return motiveText(units, cols, t, rows);
}

bool occluded(const Vec3& p) { return p.array().isNaN().all(); }

/// what() of the CsvError `f` throws, or "" if none.
template <class F>
QString errorOf(F f) {
    try {
        f();
    } catch (const CsvError& e) {
        return QString::fromStdString(e.what());
    }
    return {};
}

void writeText(const QString& path, const std::string& text) {
    std::ofstream out(path.toStdString(), std::ios::binary);
    out << text;
    QVERIFY(out.good());
}

/// Replaces the first occurrence of `from` in `text` (which must hold it).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    if (at == std::string::npos) qFatal("test text lacks '%s'", from.c_str());
    return text.replace(at, from.size(), to);
}

MarkerSeries randomSeries(std::uint64_t seed, std::size_t markers, std::size_t frames) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 0.1);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    MarkerSeries s;
    for (std::size_t k = 0; k < markers; ++k)
        s.names.push_back(k % 3 == 2 ? std::to_string(k) : "marker " + std::to_string(k));
    double t = -0.5;
    for (std::size_t f = 0; f < frames; ++f) {
        t += 1.0 / 240 * (0.5 + uniform(rng));
        s.t.push_back(t);
        for (std::size_t k = 0; k < markers; ++k) {
            const Vec3 p(normal(rng), normal(rng), normal(rng) * 1e-7);  // small and large values
            s.p.push_back(uniform(rng) < 0.1 ? Vec3::Constant(std::nan("")) : p);
        }
    }
    return s;
}

bool sameBits(double a, double b) {
    return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

class TestMarkers : public QObject {
    Q_OBJECT
private slots:
    void motiveMillimetres();
    void motiveMetresEqualsMillimetres();
    void motiveColumnsKeyedByNameNotPosition();
    void motiveRigidBodyMarkersOnRequest();
    void motiveBadFiles_data();
    void motiveBadFiles();
    void motiveTolerantSkipsBadRows();
    void motiveFileAndPathErrors();
    void plainRead();
    void plainRoundTripBitForBit();
    void plainBadFiles_data();
    void plainBadFiles();
    void plainTolerant();
    void plainWriterRefusesWhatItCannotWrite();
    void seriesLookups();
    void fileReadersStreamLikeTextReaders();
};

void TestMarkers::motiveMillimetres() {
    const MarkerSeries s = parseMotiveCsv(scene("Millimeters", false), "take.csv");
    QCOMPARE(s.names, (std::vector<std::string>{"RB1:Marker1", "tip_ robot", "m2", "Unlabeled 1000"}));
    QCOMPARE(s.frames(), std::size_t{4});
    QCOMPARE(s.p.size(), std::size_t{16});
    for (int f = 0; f < 4; ++f) {
        QCOMPARE(s.t[f], std::strtod(fixed(f / 120.0, 6).c_str(), nullptr));
        for (int k = 0; k < 4; ++k) {
            const Vec3& p = s.at(f, k);
            const bool gone = (k == 0 && f == 1) || (k == 1 && f == 2) || (k == 3 && f == 3);
            if (gone) {
                QVERIFY2(occluded(p), qPrintable(QString("frame %1 marker %2").arg(f).arg(k)));
                continue;
            }
            // Millimetres times 0.001, exactly as the reader computes it.
            for (int a = 0; a < 3; ++a) QCOMPARE(p[a], valueMm(k, f, a) * 0.001);
        }
    }
}

void TestMarkers::motiveMetresEqualsMillimetres() {
    const MarkerSeries mm = parseMotiveCsv(scene("Millimeters", false));
    const MarkerSeries m = parseMotiveCsv(scene("Meters", true));
    QCOMPARE(m.names, mm.names);
    QCOMPARE(m.t, mm.t);
    for (std::size_t i = 0; i < m.p.size(); ++i) {
        QCOMPARE(occluded(m.p[i]), occluded(mm.p[i]));
        // %.9f metres against %.6f millimetres times 0.001: the same decimal, within 1 ulp.
        if (!occluded(m.p[i])) QVERIFY((m.p[i] - mm.p[i]).lpNorm<Eigen::Infinity>() < 1e-16);
    }
    // Centimetres too.
    std::string cm = scene("Millimeters", false);
    cm = replaced(cm, "Length Units,Millimeters", "Length Units,Centimeters");
    const MarkerSeries c = parseMotiveCsv(cm);
    QCOMPARE(c.at(0, 2)[0], valueMm(2, 0, 0) * 0.01);
}

void TestMarkers::motiveColumnsKeyedByNameNotPosition() {
    // Two markers whose blocks are swapped and whose axes are interleaved: the same series as
    // the plain order (names in the order of first appearance).
    const std::vector<double> t{0.0, 0.5};
    const std::vector<Col> plain{{"Marker", "a", "Position", "X"}, {"Marker", "a", "Position", "Y"},
                                 {"Marker", "a", "Position", "Z"}, {"Marker", "b", "Position", "X"},
                                 {"Marker", "b", "Position", "Y"}, {"Marker", "b", "Position", "Z"}};
    const std::vector<Col> mixed{{"Marker", "a", "Position", "Z"}, {"Marker", "b", "Position", "Y"},
                                 {"Bone", "a", "Position", "X"},   {"Marker", "a", "Position", "X"},
                                 {"Marker", "b", "Position", "X"}, {"Marker", "a", "Position", "Y"},
                                 {"Marker", "b", "Position", "Z"}};
    const std::vector<std::vector<std::string>> rowsPlain{{"1", "2", "3", "4", "5", "6"},
                                                          {"7", "8", "9", "10", "11", "12"}};
    const std::vector<std::vector<std::string>> rowsMixed{{"3", "5", "99", "1", "4", "2", "6"},
                                                          {"9", "11", "99", "7", "10", "8", "12"}};
    const MarkerSeries p = parseMotiveCsv(motiveText("Meters", plain, t, rowsPlain));
    const MarkerSeries m = parseMotiveCsv(motiveText("Meters", mixed, t, rowsMixed));
    QCOMPARE(m.names, (std::vector<std::string>{"a", "b"}));
    QCOMPARE(m.t, p.t);
    for (std::size_t i = 0; i < p.p.size(); ++i) QVERIFY(m.p[i] == p.p[i]);
    QCOMPARE(m.at(1, 1), Vec3(10, 11, 12));
}

void TestMarkers::motiveRigidBodyMarkersOnRequest() {
    MotiveOptions o;
    o.rigidBodyMarkers = true;
    const MarkerSeries s = parseMotiveCsv(scene("Millimeters", false), "take.csv", o);
    QCOMPARE(s.names, (std::vector<std::string>{"RB1:Marker1 (rigid body marker)", "RB1:Marker1",
                                                "tip_ robot", "m2", "Unlabeled 1000"}));
    for (int f = 0; f < 4; ++f)
        for (int a = 0; a < 3; ++a) QCOMPARE(s.at(f, 0)[a], valueMm(9, f, a) * 0.001);
}

void TestMarkers::motiveBadFiles_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("message");
    const std::string good = scene("Millimeters", false);
    const auto row = [](const char* name, const std::string& text, const char* message) {
        QTest::newRow(name) << QString::fromStdString(text) << QString(message);
    };
    // Line numbers: 1 metadata, 2 blank, 3 Type, 4 Name, 5 ID, 6 component, 7 axis, 8.. data.
    row("empty", "", "take.csv: empty file");
    row("not motive", "t,marker,x,y,z\n0,a,1,2,3\n",
        "take.csv:1: not a Motive CSV export: the first row starts with 't'");
    row("format 1.1", replaced(good, "Format Version,1.23", "Format Version,1.1"),
        "take.csv:1: Format Version '1.1' is not supported (1.2x only)");
    row("no units", replaced(good, "Length Units,Millimeters,", ""),
        "take.csv:1: no 'Length Units' in the metadata row");
    row("unknown units", replaced(good, "Length Units,Millimeters", "Length Units,Inches"),
        "take.csv:1: unknown Length Units 'Inches'");
    row("no time column", replaced(good, "Frame,Time (Seconds)", "Frame,Seconds"),
        "take.csv:7: no 'Time (Seconds)' column");
    row("no type row", replaced(good, ",Type,", ",Kind,"),
        "take.csv:3: unknown Motive header row 'Kind'");
    row("missing name row", replaced(good, ",Name,", ",ID,"),
        "take.csv:7: no Name row before the axis row");
    row("no axis row", good.substr(0, good.find("Frame,")), "take.csv: no axis row");
    row("marker without Z", replaced(good, "Y,Z,Z,X,Y", "Y,W,Z,X,Y"),
        "take.csv:7: column 20 (Marker 'tip, robot' Position): axis 'W', expected X, Y or Z");
    row("marker missing an axis",
        motiveText("Meters", {{"Marker", "a", "Position", "X"}, {"Marker", "a", "Position", "Y"},
                              {"Marker", "b", "Position", "Z"}},
                   {0.0}, {{"1", "2", "3"}}),
        "take.csv:7: Marker 'a' has no Position Z column");
    row("no markers",
        motiveText("Meters", {{"Rigid Body Marker", "a", "Position", "X"},
                              {"Rigid Body Marker", "a", "Position", "Y"},
                              {"Rigid Body Marker", "a", "Position", "Z"}},
                   {0.0}, {{"1", "2", "3"}}),
        "take.csv:3: no Marker columns with a Position (there are Rigid Body Marker columns: "
        "ask for those)");
    row("column twice", replaced(good, "Y,Z,Z,X,Y", "Y,Z,Z,X,X"),
        "take.csv:7: Marker 'm2' Position X twice (columns 22 and 23)");
    row("non-numeric cell", replaced(good, "210.125000", "210.1x"),
        "take.csv:9: m2 X: not a number: '210.1x'");
    row("nan cell", replaced(good, "210.125000", "nan"), "take.csv:9: m2 X: not a number: 'nan'");
    row("time goes back", replaced(good, "2,0.016667", "2,0.001"),
        "take.csv:10: time '0.001' does not increase");
    row("time repeated", replaced(good, "2,0.016667", "2,0.008333"),
        "take.csv:10: time '0.008333' does not increase");
    row("no time", replaced(good, "2,0.016667", "2,"), "take.csv:10: no time (column 2)");
    row("too many cells", replaced(good, "\n3,0.025000,", "\n3,0.025000,1,1,1,1,1,1,1,1,1,1,1,1,1,"),
        "take.csv:11: expected at most 26 cells, got 36");
    row("open quote", replaced(good, "Unlabeled 1000\n", "\"Unlabeled 1000\n"),
        "take.csv:4: a quoted cell is not closed");
    row("text after a quote", replaced(good, "\"tip, robot\"", "\"tip, robot\"x"),
        "take.csv:4: text after a quoted cell: 'x,");
    // "tip, robot" and "tip_ robot" are different names in Motive, the same once written.
    row("two names alike", replaced(good, ",m2,m2,m2", ",tip_ robot,tip_ robot,tip_ robot"),
        "take.csv:4: two markers named 'tip_ robot'");
}

void TestMarkers::motiveBadFiles() {
    QFETCH(QString, text);
    QFETCH(QString, message);
    const QString e = errorOf([&] { parseMotiveCsv(text.toStdString(), "take.csv"); });
    QVERIFY2(e.startsWith(message), qPrintable("got: " + e + "\nwant: " + message));
}

void TestMarkers::motiveTolerantSkipsBadRows() {
    std::string text = scene("Millimeters", false);
    text = replaced(text, "210.125000", "oops");            // line 9 (frame 1)
    text = replaced(text, "\n3,0.025000,", "\n3,0.001,");   // line 11: time goes back
    MotiveOptions o;
    o.tolerant = true;
    MarkerReadReport report;
    const MarkerSeries s = parseMotiveCsv(text, "take.csv", o, &report);
    QCOMPARE(s.frames(), std::size_t{2});
    QCOMPARE(s.t[1], std::strtod("0.016667", nullptr));
    QCOMPARE(report.skippedRows, std::size_t{2});
    QCOMPARE(report.warnings.size(), std::size_t{2});
    QVERIFY2(report.warnings[0].rfind("take.csv:9: m2 X: not a number: 'oops'", 0) == 0,
             report.warnings[0].c_str());
    QVERIFY2(report.warnings[1].rfind("take.csv:11: time '0.001' does not increase", 0) == 0,
             report.warnings[1].c_str());
    // The same text is refused strictly at the first bad row; a bad header throws even when
    // tolerant.
    QVERIFY(errorOf([&] { parseMotiveCsv(text, "take.csv"); }).startsWith("take.csv:9: "));
    const std::string badHeader = replaced(text, "Length Units,Millimeters", "Length Units,Feet");
    QVERIFY(errorOf([&] { parseMotiveCsv(badHeader, "take.csv", o); }).startsWith("take.csv:1: "));
    // At most kMaxMarkerWarnings messages, every row counted.
    std::string many = scene("Millimeters", false);
    for (int i = 0; i < 150; ++i) many += "x,,2\n";
    MarkerReadReport r2;
    QCOMPARE(parseMotiveCsv(many, "m.csv", o, &r2).frames(), std::size_t{4});
    QCOMPARE(r2.skippedRows, std::size_t{150});
    QCOMPARE(r2.warnings.size(), kMaxMarkerWarnings);
}

void TestMarkers::motiveFileAndPathErrors() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("take.csv");
    // CRLF line ends and a byte order mark, as Windows tools write them.
    std::string text = scene("Millimeters", false);
    std::string crlf = "\xEF\xBB\xBF";
    for (char c : text) {
        if (c == '\n') crlf += '\r';
        crlf += c;
    }
    writeText(path, crlf);
    const MarkerSeries s = readMotiveCsv(path.toStdString());
    const MarkerSeries ref = parseMotiveCsv(text);
    QCOMPARE(s.names, ref.names);
    QCOMPARE(s.t, ref.t);
    writeText(path, replaced(crlf, "210.125000", "bad"));
    QCOMPARE(errorOf([&] { readMotiveCsv(path.toStdString()); }),
             path + ":9: m2 X: not a number: 'bad'");
    const QString missing = errorOf([&] { readMotiveCsv(dir.filePath("none.csv").toStdString()); });
    QVERIFY2(missing.startsWith(dir.filePath("none.csv") + ": "), qPrintable(missing));
    const QString isDir = errorOf([&] { readMotiveCsv(dir.path().toStdString()); });
    QVERIFY2(isDir.startsWith(dir.path() + ": ") && isDir.contains("directory"), qPrintable(isDir));
}

void TestMarkers::plainRead() {
    // Extra column after the known ones; marker 'b' missing in frame 0.5 (no row), 'a'
    // occluded by empty cells, '7' a number used as a name, one partial row (occluded).
    const std::string text =
        "t,marker,x,y,z,quality\n"
        "0,a,0.001,0.002,0.003,1\n"
        "0,b,1,2,3,1\n"
        "0, 7 ,4,5,6,0.5\n"
        "\n"
        "0.5,a,,,,0\n"
        "0.5,7,-1e-3,+2,3.5,1\n"
        "1,b,10,,30,1\n"
        "1,a,7,8,9,1\n";
    const MarkerSeries s = parseMarkerCsv(text, "m.csv");
    QCOMPARE(s.names, (std::vector<std::string>{"a", "b", "7"}));
    QCOMPARE(s.t, (std::vector<double>{0, 0.5, 1}));
    QCOMPARE(s.at(0, 0), Vec3(0.001, 0.002, 0.003));
    QCOMPARE(s.at(0, 2), Vec3(4, 5, 6));
    QVERIFY(occluded(s.at(1, 0)));
    QVERIFY(occluded(s.at(1, 1)));
    QCOMPARE(s.at(1, 2), Vec3(-1e-3, 2, 3.5));
    QVERIFY(occluded(s.at(2, 1)));
    QCOMPARE(s.at(2, 0), Vec3(7, 8, 9));
    QVERIFY(occluded(s.at(2, 2)));
    // Columns are found by name.
    const MarkerSeries r = parseMarkerCsv("marker,z,y,x,t\na,3,2,1,0\n");
    QCOMPARE(r.at(0, 0), Vec3(1, 2, 3));
}

void TestMarkers::plainRoundTripBitForBit() {
    const MarkerSeries s = randomSeries(7, 15, 500);
    std::ostringstream out;
    writeMarkerCsv(out, s);
    const std::string text = out.str();
    QVERIFY(text.rfind("t,marker,x,y,z\n", 0) == 0);
    const MarkerSeries r = parseMarkerCsv(text, "round.csv");
    QCOMPARE(r.names, s.names);
    QCOMPARE(r.t.size(), s.t.size());
    for (std::size_t f = 0; f < s.t.size(); ++f) QVERIFY(sameBits(r.t[f], s.t[f]));
    QCOMPARE(r.p.size(), s.p.size());
    std::size_t gone = 0;
    for (std::size_t i = 0; i < s.p.size(); ++i) {
        for (int a = 0; a < 3; ++a)
            QVERIFY2(sameBits(r.p[i][a], s.p[i][a]), qPrintable(QString("position %1").arg(i)));
        gone += occluded(s.p[i]);
    }
    QVERIFY(gone > 500);  // about 10 % of 7500 occluded: the empty cells were exercised
    // Through a file as well.
    QTemporaryDir dir;
    const std::string path = dir.filePath("markers.csv").toStdString();
    writeMarkerCsvFile(path, s);
    const MarkerSeries f = readMarkerCsv(path);
    QCOMPARE(f.names, s.names);
    QVERIFY(f.p.size() == s.p.size() && f.t == s.t);
    // A non-finite coordinate is written as occluded.
    MarkerSeries inf = s;
    inf.p[0] = Vec3(1, INFINITY, 2);
    std::ostringstream o2;
    writeMarkerCsv(o2, inf);
    QVERIFY(occluded(parseMarkerCsv(o2.str()).p[0]));
}

void TestMarkers::plainBadFiles_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("message");
    const auto row = [](const char* name, const char* text, const char* message) {
        QTest::newRow(name) << QString(text) << QString(message);
    };
    row("empty", "\n  \n", "m.csv: no header row (the file is empty)");
    row("no z column", "t,marker,x,y\n", "m.csv:1: no column 'z'");
    row("duplicate column", "t,marker,x,y,z,x\n", "m.csv:1: duplicate column 'x'");
    row("empty column name", "t,marker,,x,y,z\n", "m.csv:1: empty column name (column 3)");
    row("cells", "t,marker,x,y,z\n0,a,1,2\n", "m.csv:2: expected 5 cells, got 4");
    row("not a number", "t,marker,x,y,z\n0,a,1,2,3\n\n0,a,1,2m,3\n",
        "m.csv:4: column 'y': not a number: '2m'");
    row("inf", "t,marker,x,y,z\n0,a,inf,2,3\n", "m.csv:2: column 'x': not a number: 'inf'");
    row("no time", "t,marker,x,y,z\n,a,1,2,3\n", "m.csv:2: no time");
    row("no name", "t,marker,x,y,z\n0, ,1,2,3\n", "m.csv:2: no marker name");
    row("name with comma", "t,marker,x,y,z\n0,\"a,b\",1,2,3\n",
        "m.csv:2: marker name 'a,b' has a comma, a quote or a control byte");
    row("time goes back", "t,marker,x,y,z\n1,a,1,2,3\n0.5,b,1,2,3\n",
        "m.csv:3: t '0.5' goes back");
    row("marker twice", "t,marker,x,y,z\n1,a,1,2,3\n1,b,1,2,3\n1,a,4,5,6\n",
        "m.csv:4: marker 'a' twice at t = '1'");
}

void TestMarkers::plainBadFiles() {
    QFETCH(QString, text);
    QFETCH(QString, message);
    const QString e = errorOf([&] { parseMarkerCsv(text.toStdString(), "m.csv"); });
    QVERIFY2(e.startsWith(message), qPrintable("got: " + e + "\nwant: " + message));
}

void TestMarkers::plainTolerant() {
    const std::string text =
        "t,marker,x,y,z\n"
        "0,a,1,2,3\n"
        "0,a,9,9,9\n"     // twice in a frame: skipped
        "0.5,b,1,x,3\n"   // not a number: skipped
        "-0.25,b,1,2,3\n"  // goes back: skipped
        "1,b,4,5,6\n";
    MarkerReadOptions o;
    o.tolerant = true;
    MarkerReadReport report;
    const MarkerSeries s = parseMarkerCsv(text, "m.csv", o, &report);
    QCOMPARE(s.names, (std::vector<std::string>{"a", "b"}));
    QCOMPARE(s.t, (std::vector<double>{0, 1}));
    QCOMPARE(s.at(0, 0), Vec3(1, 2, 3));
    QVERIFY(occluded(s.at(0, 1)) && occluded(s.at(1, 0)));
    QCOMPARE(s.at(1, 1), Vec3(4, 5, 6));
    QCOMPARE(report.skippedRows, std::size_t{3});
    QCOMPARE(report.warnings.size(), std::size_t{3});
    QVERIFY(report.warnings[0].rfind("m.csv:3: marker 'a' twice", 0) == 0);
    QVERIFY(report.warnings[1].rfind("m.csv:4: column 'y': not a number", 0) == 0);
    QVERIFY(report.warnings[2].rfind("m.csv:5: t '-0.25' goes back", 0) == 0);
    QVERIFY(errorOf([&] { parseMarkerCsv(text, "m.csv"); }).startsWith("m.csv:3: "));
}

void TestMarkers::plainWriterRefusesWhatItCannotWrite() {
    MarkerSeries s;
    s.names = {"a", "b"};
    s.t = {0, 1};
    s.p.assign(4, Vec3(1, 2, 3));
    const auto refused = [](const MarkerSeries& bad) {
        std::ostringstream out;
        try {
            writeMarkerCsv(out, bad);
        } catch (const std::invalid_argument&) {
            return out.str().empty();  // nothing written before the refusal
        }
        return false;
    };
    QVERIFY(!refused(s));
    for (const char* name : {"", "a,b", "a\"b", " a", "a\n", "\x1b[2J"}) {
        MarkerSeries bad = s;
        bad.names[1] = name;
        QVERIFY2(refused(bad), name);
    }
    MarkerSeries twice = s;
    twice.names[1] = "a";
    QVERIFY(refused(twice));
    MarkerSeries size = s;
    size.p.pop_back();
    QVERIFY(refused(size));
    MarkerSeries time = s;
    time.t[1] = 0;
    QVERIFY(refused(time));
    time.t[1] = NAN;
    QVERIFY(refused(time));
}

void TestMarkers::seriesLookups() {
    const MarkerSeries s = parseMarkerCsv("t,marker,x,y,z\n0,a,1,2,3\n0.5,b,1,2,3\n1,a,1,2,3\n");
    QCOMPARE(s.find("b"), 1);
    QCOMPARE(s.find("c"), -1);
    QCOMPARE(s.frameAtOrAfter(-1.0), std::size_t{0});
    QCOMPARE(s.frameAtOrAfter(0.5), std::size_t{1});
    QCOMPARE(s.frameAtOrAfter(0.6), std::size_t{2});
    QCOMPARE(s.frameAtOrAfter(2.0), std::size_t{3});
}

void TestMarkers::fileReadersStreamLikeTextReaders() {
    // The readers on a path read 64 KiB at a time: files of several chunks, every line end
    // and chunk boundary somewhere, the same series bit for bit as the readers on text.
    QTemporaryDir dir;
    const std::string path = dir.filePath("f.csv").toStdString();
    std::ostringstream out;
    writeMarkerCsv(out, randomSeries(3, 15, 400));  // about 400 KB
    for (const std::string& text : {out.str(), out.str().substr(0, out.str().size() - 1)}) {
        writeText(QString::fromStdString(path), text);  // with and without the last line end
        const MarkerSeries a = parseMarkerCsv(text, path), b = readMarkerCsv(path);
        QVERIFY(text.size() > 6 * 65536);
        QCOMPARE(b.names, a.names);
        QCOMPARE(b.t.size(), a.t.size());
        QVERIFY(std::equal(a.p.begin(), a.p.end(), b.p.begin(), [](const Vec3& x, const Vec3& y) {
            return sameBits(x[0], y[0]) && sameBits(x[1], y[1]) && sameBits(x[2], y[2]);
        }));
    }
    // A Motive take of 3000 frames.
    std::string take = scene("Millimeters", false);
    const std::size_t lastRow = take.rfind("\n3,");
    std::string rows;
    for (int f = 4; f < 3000; ++f) {
        char time[32];
        std::snprintf(time, sizeof time, "%d,%.6f", f, f / 120.0);
        rows += time + take.substr(take.find(',', take.find(',', lastRow + 1) + 1),
                                   take.size() - 1 - take.find(',', take.find(',', lastRow + 1) + 1)) +
                "\n";
    }
    take += rows;
    writeText(QString::fromStdString(path), take);
    const MarkerSeries m = readMotiveCsv(path), n = parseMotiveCsv(take, path);
    QCOMPARE(m.frames(), std::size_t{3000});
    QVERIFY(m.names == n.names && m.t == n.t && m.p.size() == n.p.size());
    // The same errors, with the same line numbers, either way.
    const std::string bad = replaced(take, "\n2000,", "\n2000,x");
    writeText(QString::fromStdString(path), bad);
    const QString e = errorOf([&] { readMotiveCsv(path); });
    QCOMPARE(e, errorOf([&] { parseMotiveCsv(bad, path); }));
    QVERIFY2(e.startsWith(QString::fromStdString(path) + ":2008: "), qPrintable(e));
    // A line over 1 MiB is refused by the file reader (bounded memory), named with its line.
    std::string longLine = "t,marker,x,y,z\n0,a,1,2,3\n0.5,b,1,2," + std::string(kMaxCsvLineBytes, '1') + "\n";
    writeText(QString::fromStdString(path), longLine);
    QCOMPARE(errorOf([&] { readMarkerCsv(path); }),
             QString::fromStdString(path) + ":3: line longer than 1048576 bytes");
    // An empty file.
    writeText(QString::fromStdString(path), "");
    QCOMPARE(errorOf([&] { readMarkerCsv(path); }),
             QString::fromStdString(path) + ": no header row (the file is empty)");
}

QTEST_APPLESS_MAIN(TestMarkers)
#include "tst_markers.moc"
