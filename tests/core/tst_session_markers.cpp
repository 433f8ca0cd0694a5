// Tests of a session's indexed markers.csv (issue 11, "markers read whole"): the index written
// while recording equals the one rebuilt from the file, a missing, cut or stale index is rebuilt
// (extending what is valid), a torn last line is dropped, bad rows are reported with file and
// line, and the frames read block by block equal readMarkerCsv's whole-file read frame for
// frame, bit for bit.

#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "ctr/markers.h"
#include "ctr/session.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void spit(const std::string& path, const std::string& text, bool append = false) {
    std::ofstream out(path, std::ios::binary | (append ? std::ios::app : std::ios::trunc));
    out << text;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Every frame of the stream, block by block, on the stream's names at the end.
MarkerSeries allFrames(MarkerStream& m, MarkerReadReport* report = nullptr) {
    std::vector<MarkerSeries> parts;
    for (std::size_t b = 0; b < m.rows().blockCount(); ++b) parts.push_back(m.readFrames(b, report));
    MarkerSeries all;
    all.names = m.names();
    for (const MarkerSeries& part : parts)
        for (std::size_t f = 0; f < part.frames(); ++f) {
            all.t.push_back(part.t[f]);
            for (std::size_t k = 0; k < all.markers(); ++k)
                all.p.push_back(k < part.markers() ? Vec3(part.at(f, k)) : Vec3(Vec3::Constant(kNaN)));
        }
    return all;
}

/// Equal frame for frame: names, times and positions bit for bit (NaN as NaN).
QString compareSeries(const MarkerSeries& a, const MarkerSeries& b) {
    if (a.names != b.names) return "names differ";
    if (a.frames() != b.frames())
        return QString("frames %1 vs %2").arg(a.frames()).arg(b.frames());
    for (std::size_t f = 0; f < a.frames(); ++f) {
        if (!sameBits(a.t[f], b.t[f])) return QString("t of frame %1").arg(f);
        for (std::size_t k = 0; k < a.markers(); ++k)
            for (int c = 0; c < 3; ++c)
                if (!(sameBits(a.at(f, k)[c], b.at(f, k)[c]) || (std::isnan(a.at(f, k)[c]) && std::isnan(b.at(f, k)[c]))))
                    return QString("frame %1 marker %2").arg(f).arg(k);
    }
    return {};
}

SessionInfo makeInfo() {
    SessionInfo info;
    info.ctrsenseVersion = "0.1.0";
    info.startUtc = utcNow();
    info.startSteadyNs = 1'000'000'000;
    info.robot = test::paperTwoTubeRobot();
    info.correspondence = defaultCorrespondence(15, 0.005);
    return info;
}

/// A recording of `frames` frames of 15 markers at 240 Hz (marker k occluded every 37th frame
/// from frame k on); a few wrench rows.
void record(const std::string& dir, int frames) {
    const SessionInfo info = makeInfo();
    SessionWriter w(dir, info, {});
    WrenchSample s;
    s.hostNs = info.startSteadyNs;
    w.appendWrench(s);
    MarkerFrame f;
    f.count = 15;
    for (int i = 0; i < frames; ++i) {
        f.hostNs = info.startSteadyNs + std::int64_t{i} * 1'000'000'000 / 240;
        for (int k = 0; k < 15; ++k)
            f.p_W[static_cast<std::size_t>(k)] =
                (i - k) % 37 == 0 ? Vec3(Vec3::Constant(kNaN))
                                  : Vec3(1e-3 * std::sin(0.01 * i + k), -0.002 * k, 0.1 + 1e-6 * i);
        QVERIFY(w.appendMarkers(f));
        w.pump(f.hostNs);
    }
    QVERIFY(w.close());
}

}  // namespace

class TestSessionMarkers : public QObject {
    Q_OBJECT
private slots:
    void indexWrittenWhileRecordingEqualsTheRebuiltOne();
    void blockReadsEqualTheWholeFileRead();
    void cutIndexIsExtendedAndStaleIndexRebuilt();
    void tornLastLineIsDropped();
    void badRowsAreReportedWithFileAndLine();
    void blockAtFindsTheFrame();
    void cropStreamsTheMarkers();
};

void TestSessionMarkers::indexWrittenWhileRecordingEqualsTheRebuiltOne() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 480);  // 2 s: 7200 rows
    const std::string path = dir + "/markers.csv";
    const std::string written = slurp(path + ".index");
    {
        Session s(dir);
        QVERIFY(s.markers());
        QVERIFY(s.indexesComplete());
        const StreamReader& r = s.markers()->rows();
        QVERIFY(r.indexNote().empty());
        // Blocks end between frames: 67 frames of 15 rows (1005 >= 1000), the last the rest.
        QCOMPARE(r.blockCount(), std::size_t{8});
        for (std::size_t b = 0; b + 1 < r.blockCount(); ++b) QCOMPARE(r.block(b).rows, std::uint32_t{1005});
        QCOMPARE(r.block(7).rows, std::uint32_t{7200 - 7 * 1005});
        QCOMPARE(r.rowCount(), std::uint64_t{7200});
        for (std::size_t b = 1; b < r.blockCount(); ++b) QVERIFY(r.block(b).t0 > r.block(b - 1).t1);
        QCOMPARE(s.markers()->names().size(), std::size_t{15});
        QCOMPARE(s.markers()->names().front(), std::string("m1"));
    }
    fs::remove(path + ".index");
    {
        Session s(dir);
        QVERIFY(!s.indexesComplete());
        QVERIFY(s.buildIndexes());
        QVERIFY(s.indexesComplete());
    }
    QCOMPARE(QString::fromStdString(slurp(path + ".index")), QString::fromStdString(written));
}

void TestSessionMarkers::blockReadsEqualTheWholeFileRead() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 300);
    {
        Session s(dir);
        const MarkerSeries whole = readMarkerCsv(dir + "/markers.csv");
        QCOMPARE(whole.frames(), std::size_t{300});
        const QString diff = compareSeries(allFrames(*s.markers()), whole);
        QVERIFY2(diff.isEmpty(), qPrintable(diff));
    }
    // A hand-written file: a marker that first appears late, missing rows, blank lines, CRLF,
    // a bad row and frames of one row each over several blocks.
    std::string text = "t,marker,x,y,z\n";
    for (int i = 0; i < 2500; ++i) {
        const std::string t = std::to_string(0.01 * i);
        text += t + ",a," + std::to_string(i) + ",0,0\n";
        if (i % 3 == 0) text += t + ",b,,,\r\n";
        if (i >= 1700) text += t + ",late,1,2," + std::to_string(i) + "\n";
        if (i == 1200) text += "\n" + t + ",a,1,2\n";  // blank, then too few cells
    }
    spit(dir + "/markers.csv", text);
    fs::remove(dir + "/markers.csv.index");
    Session s(dir);
    QVERIFY(s.buildIndexes());
    MarkerReadOptions o;
    o.tolerant = true;
    MarkerReadReport wholeReport, blockReport;
    const MarkerSeries whole = readMarkerCsv(dir + "/markers.csv", o, &wholeReport);
    QCOMPARE(whole.names, (std::vector<std::string>{"a", "b", "late"}));
    QVERIFY(s.markers()->rows().blockCount() >= 3);
    const MarkerSeries blocks = allFrames(*s.markers(), &blockReport);
    const QString diff = compareSeries(blocks, whole);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    QCOMPARE(blockReport.warnings, wholeReport.warnings);
    QCOMPARE(blockReport.skippedRows, std::size_t{1});
    // A window: the frames of [5, 20] s from the blocks that hold them.
    const MarkerSeries window = s.markers()->readRange(5, 20);
    const std::size_t first = whole.frameAtOrAfter(5);
    QCOMPARE(window.frames(), whole.frameAtOrAfter(20 + 1e-9) - first);
    QCOMPARE(window.names, whole.names);
    for (std::size_t f = 0; f < window.frames(); ++f) {
        QVERIFY(sameBits(window.t[f], whole.t[first + f]));
        QVERIFY(sameBits(window.at(f, 0).x(), whole.at(first + f, 0).x()));
    }
}

void TestSessionMarkers::cutIndexIsExtendedAndStaleIndexRebuilt() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 480);
    const std::string path = dir + "/markers.csv", index = path + ".index";
    const std::string written = slurp(index);
    const MarkerSeries whole = readMarkerCsv(path);
    // A recording killed after the index's 3rd block: the index stops there.
    std::string cut;
    {
        std::istringstream in(written);
        std::string line;
        for (int n = 0; n < 4 && std::getline(in, line); ++n) cut += line + "\n";
    }
    spit(index, cut);
    {
        Session s(dir);
        MarkerStream& m = *s.markers();
        QVERIFY(m.rows().indexNote().empty());  // valid as far as it goes: kept
        QCOMPARE(m.rows().blockCount(), std::size_t{3});
        QVERIFY(!s.indexesComplete());
        QVERIFY(s.buildIndexes());
        QCOMPARE(m.rows().blockCount(), std::size_t{8});
        const QString diff = compareSeries(allFrames(m), whole);
        QVERIFY2(diff.isEmpty(), qPrintable(diff));
    }
    QCOMPARE(QString::fromStdString(slurp(index)), QString::fromStdString(written));
    // The file replaced under its index (a shorter recording): the index is stale, dropped,
    // rebuilt.
    const std::string other = tmp.filePath("other").toStdString();
    record(other, 300);
    fs::copy_file(other + "/markers.csv", path, fs::copy_options::overwrite_existing);
    Session s(dir);
    MarkerStream& m = *s.markers();
    QVERIFY2(QString::fromStdString(m.rows().indexNote()).contains("stale"), m.rows().indexNote().c_str());
    QVERIFY(s.buildIndexes());
    MarkerReadOptions o;
    o.tolerant = true;
    const QString diff = compareSeries(allFrames(m), readMarkerCsv(path, o));
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    QCOMPARE(m.rows().rowCount(), std::uint64_t{300 * 15});
}

void TestSessionMarkers::tornLastLineIsDropped() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 100);
    const std::string path = dir + "/markers.csv";
    spit(path, "100,m1,1,2", true);  // killed mid-line: line 1502
    Session s(dir);
    QVERIFY(!s.indexesComplete());
    QVERIFY(s.buildIndexes());
    const MarkerSeries all = allFrames(*s.markers());
    QCOMPARE(all.frames(), std::size_t{100});
    QVERIFY(all.t.back() < 1.0);
    bool warned = false;
    for (const std::string& w : s.warnings())
        warned = warned || QString::fromStdString(w).startsWith(QString::fromStdString(path + ":1502: the last line has no line end"));
    QVERIFY(warned);
}

void TestSessionMarkers::badRowsAreReportedWithFileAndLine() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 10);
    const std::string path = dir + "/markers.csv";
    spit(path,
         "t,marker,x,y,z\n"
         "0.1,m1,1,2,3\n"
         "0.1,m1,4,5,6\n"        // line 3: m1 twice in one frame
         "abc,m2,1,2,3\n"        // line 4: t is not a number
         "0.2,m1,1,2\n"          // line 5: too few cells
         "0.05,m1,1,2,3\n"       // line 6: t goes back
         "0.3,m\"x,1,2,3\n"      // line 7: a quote in the name
         "0.3,m2,1,x,3\n"        // line 8: y is not a number
         "0.3,m1,7,8,9\n");
    fs::remove(path + ".index");
    Session s(dir);
    QVERIFY(s.buildIndexes());
    MarkerReadReport report;
    const MarkerSeries all = allFrames(*s.markers(), &report);
    QCOMPARE(all.frames(), std::size_t{2});
    QCOMPARE(all.names, (std::vector<std::string>{"m1"}));
    QVERIFY(all.at(1, 0) == Vec3(7, 8, 9));
    QCOMPARE(report.skippedRows, std::size_t{6});
    const char* lines[] = {":3: marker", ":4:", ":5: expected 5 cells", ":6: t", ":7: marker name", ":8: column 'y'"};
    for (std::size_t i = 0; i < 6; ++i)
        QVERIFY2(QString::fromStdString(report.warnings.at(i)).startsWith(QString::fromStdString(path + lines[i])),
                 report.warnings.at(i).c_str());
    // The index's scan reported the rows it could not index, with their lines too.
    bool indexWarned = false;
    for (const std::string& w : s.markers()->rows().warnings())
        indexWarned = indexWarned || QString::fromStdString(w).startsWith(QString::fromStdString(path + ":4:"));
    QVERIFY(indexWarned);
}

void TestSessionMarkers::blockAtFindsTheFrame() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 480);
    const MarkerSeries whole = readMarkerCsv(dir + "/markers.csv");
    Session s(dir);
    MarkerStream& m = *s.markers();
    // A seek: the block of t holds the newest frame at or before t (one block read).
    for (std::size_t f = 0; f < whole.frames(); f += 7) {
        const double t = whole.t[f] + 1e-4;  // between frames f and f + 1 (1/240 s apart)
        const MarkerSeries block = m.readFrames(m.rows().blockAt(t));
        const std::size_t i = block.frameAtOrAfter(t);
        QVERIFY(i > 0);
        QVERIFY(sameBits(block.t[i - 1], whole.t[f]));
        QVERIFY(sameBits(block.at(i - 1, 3).y(), whole.at(f, 3).y()));
    }
}

void TestSessionMarkers::cropStreamsTheMarkers() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("rec").toStdString();
    record(dir, 480);
    const std::string out = tmp.filePath("part").toStdString();
    const CropCounts c = cropSession(dir, 0, 1.5, out);  // the wrench row is at t = 0
    const MarkerSeries whole = readMarkerCsv(dir + "/markers.csv");
    const std::size_t frames = whole.frameAtOrAfter(1.5 + 1e-12);
    QCOMPARE(c.markers, std::uint64_t{15 * frames});
    Session part(out);
    QVERIFY(part.indexesComplete());  // the crop's markers.csv has its index
    MarkerSeries expect = whole;
    expect.t.resize(frames);
    expect.p.resize(frames * 15);
    const QString diff = compareSeries(allFrames(*part.markers()), expect);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
}

QTEST_GUILESS_MAIN(TestSessionMarkers)
#include "tst_session_markers.moc"
