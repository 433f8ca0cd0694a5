// ctrsense-cli study table5 (issue 11, "The paper's Table 5, on the simulated rig"), run as a
// process on coarse grids (45 deg steps: 5 x 5 = 25 holds per outer tube and mass).
#include <QDir>
#include <QFile>
#include <QImage>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <map>
#include <string>

#include "cli_process.h"
#include "ctr/session.h"

using ctr::test::CliResult;
using ctr::test::runCli;

namespace {

/// table5.csv's rows keyed by "outer,tip,model,scheme", each column by name.
struct Table {
    QStringList header;
    std::map<QString, std::map<QString, QString>> rows;
    int count = 0;
    double at(const QString& key, const QString& column) const {
        const auto it = rows.find(key);
        if (it == rows.end()) return NAN;
        const auto c = it->second.find(column);
        return c == it->second.end() || c->second.isEmpty() ? NAN : c->second.toDouble();
    }
};

Table readTable(const QString& path) {
    Table t;
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) return t;
    const QStringList lines = QString::fromUtf8(f.readAll()).split('\n', Qt::SkipEmptyParts);
    if (lines.isEmpty()) return t;
    t.header = lines.front().split(',');
    for (int i = 1; i < lines.size(); ++i) {
        const QStringList cells = lines[i].split(',');
        if (cells.size() != t.header.size()) continue;
        std::map<QString, QString> row;
        for (int k = 0; k < cells.size(); ++k) row[t.header[k]] = cells[k];
        t.rows[cells[0] + "," + cells[1] + "," + cells[2] + "," + cells[3]] = row;
        ++t.count;
    }
    return t;
}

QByteArray readAll(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
}

/// The mean of the Euclidean norm of a 3-D Gaussian error of std sigma per axis (the Maxwell
/// distribution): 2 sigma sqrt(2 / pi); its standard deviation sigma sqrt(3 - 8 / pi).
constexpr double kMaxwellMean = 1.5957691216057308;
const double kMaxwellStd = std::sqrt(3 - 8 / M_PI);

}  // namespace

class TestCliStudy : public QObject {
    Q_OBJECT
private slots:
    void coarseGridWritesTheTableAndSessions();
    void cosseratRecoversNoiselessMarkersAlgorithm1DoesNot();
    void markerNoiseIsTheErrorFloor();
    void sameBytesForOneAndTwoThreads();
    void badOptionsAreRefused_data();
    void badOptionsAreRefused();
    void outFolderInUseIsRefused();
};

void TestCliStudy::coarseGridWritesTheTableAndSessions() {
    QTemporaryDir tmp;
    const QString out = tmp.path() + "/study";
    QElapsedTimer timer;
    timer.start();
    const CliResult r = runCli({"study", "table5", "--out", out, "--step-deg", "45", "--outer", "100"});
    const double seconds = static_cast<double>(timer.elapsed()) / 1e3;
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    qInfo("coarse grid (2 x 25 holds): %.2f s", seconds);
    QVERIFY(seconds < 20);

    const QJsonObject json = QJsonDocument::fromJson(r.out.trimmed()).object();
    QCOMPARE(json["rows"].toInt(), 8);   // 1 outer tube x 2 masses x (3 schemes + cosserat)
    QCOMPARE(json["holds"].toInt(), 50);  // 2 x 5 x 5
    QCOMPARE(json["holds_failed"].toInt(), 0);
    QVERIFY(json["threads"].toInt() >= 1);
    QVERIFY(json["seconds"].toDouble() > 0);

    const Table t = readTable(out + "/table5.csv");
    QCOMPARE(t.header.join(','), QString("outer_mm,tip_g,model,scheme,holds,mae_backbone_mm,"
                                         "std_backbone_mm,max_backbone_mm,mae_tip_mm,std_tip_mm,"
                                         "max_tip_mm"));
    QCOMPARE(t.count, 8);
    for (const char* g : {"15", "25"}) {
        for (const char* m : {"algorithm1,paper", "algorithm1,midpoint", "algorithm1,midpoint2", "cosserat,"}) {
            const QString key = QString("100,%1,%2").arg(g, m);
            QVERIFY2(t.rows.count(key), qPrintable(key));
            // Every figure there; the mean at most the maximum, the tip's too.
            const double mean = t.at(key, "mae_backbone_mm"), mx = t.at(key, "max_backbone_mm");
            QVERIFY2(std::isfinite(mean) && mean > 0 && mean <= mx, qPrintable(key));
            QVERIFY(t.at(key, "mae_tip_mm") <= t.at(key, "max_tip_mm"));
            QVERIFY(t.at(key, "std_backbone_mm") > 0);
            QVERIFY(t.at(key, "holds") >= 1 && t.at(key, "holds") <= 25);
        }
        // The models that stay in their envelope on this grid estimate every hold.
        QCOMPARE(t.at(QString("100,%1,algorithm1,midpoint2").arg(g), "holds"), 25.0);
        QCOMPARE(t.at(QString("100,%1,cosserat,").arg(g), "holds"), 25.0);
    }

    // The sessions: one per outer tube and mass, one row per hold at t = hold index.
    for (const char* g : {"15", "25"}) {
        const std::string dir = (out + "/sessions/outer100-" + g + "g").toStdString();
        ctr::session::Session s(dir);
        QCOMPARE(s.info().estimator.filterOn, false);
        QCOMPARE(s.info().robot.tubes[1].curvedLength, 0.100);
        QCOMPARE(s.wrench().firstT(), 0.0);
        QCOMPARE(s.wrench().lastT(), 24.0);
        QCOMPARE(readAll(QString::fromStdString(dir) + "/markers.csv").count('\n'), 1 + 25 * 15);
    }

    // A study session is a session like any other: `evaluate` on it gives the table's row
    // (table5.csv has 6 significant digits).
    {
        const CliResult e = runCli({"evaluate", "--session", out + "/sessions/outer100-25g", "--scheme",
                                    "midpoint", "--json"});
        QVERIFY2(e.ranNormally() && e.exitCode == 0, e.err.constData());
        const QJsonObject j = QJsonDocument::fromJson(e.out.trimmed()).object();
        QCOMPARE(j["samples"].toInt(), 25);
        for (const char* column : {"mae_backbone_mm", "std_backbone_mm", "max_tip_mm"}) {
            const double table = t.at("100,25,algorithm1,midpoint", column);
            QVERIFY2(std::abs(j[column].toDouble() - table) <= 1e-5 * table, column);
        }
    }

    // The report beside the paper's Table 5 (100 mm / 15 g: 1.39, 1.68, 4.47, 2.94).
    const QByteArray md = readAll(out + "/table5.md");
    QVERIFY(md.contains("| 100 mm / 15 g | **paper, Table 5** | | 1.39 | 1.68 | - | 4.47 | 2.94 | - |"));
    QVERIFY(md.contains("| 100 mm / 25 g | **paper, Table 5** | | 1.91 | 2.43 | - | 6.02 | 3.98 | - |"));
    QVERIFY(md.contains("Cosserat inverse"));

    const QImage png(out + "/table5.png");
    QCOMPARE(png.size(), QSize(1600, 1000));
    // Painted: more than the white background (bars of six colours at least).
    int coloured = 0;
    for (int y = 0; y < png.height(); y += 4)
        for (int x = 0; x < png.width(); x += 4) {
            const QColor c = png.pixelColor(x, y);
            if (c.saturation() > 100) ++coloured;
        }
    QVERIFY2(coloured > 500, qPrintable(QString::number(coloured)));
}

void TestCliStudy::cosseratRecoversNoiselessMarkersAlgorithm1DoesNot() {
    QTemporaryDir tmp;
    const QString out = tmp.path() + "/study";
    const CliResult r = runCli({"study", "table5", "--out", out, "--step-deg", "45", "--outer", "75",
                                "--masses", "25", "--marker-noise-mm", "0", "--no-sensor-noise"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    const Table t = readTable(out + "/table5.csv");
    QCOMPARE(t.count, 4);
    // The simulator's own model: the inverse from the averaged wrench puts every marker where
    // the forward solve did, to the resampling (1 mm spacing) and the solvers' tolerances. The
    // issue's bound is 0.5 mm; measured about 1e-3 mm.
    const double cosserat = t.at("75,25,cosserat,", "max_backbone_mm");
    qInfo("cosserat max %.5f mm, algorithm1 midpoint2 mean %.3f mm", cosserat,
          t.at("75,25,algorithm1,midpoint2", "mae_backbone_mm"));
    QVERIFY2(cosserat < 0.05, qPrintable(QString::number(cosserat)));
    // Algorithm 1 ignores the tubes' torsion: millimetres off on the same data, at the tip most.
    for (const char* scheme : {"midpoint", "midpoint2"}) {
        const QString key = QString("75,25,algorithm1,%1").arg(scheme);
        QCOMPARE(t.at(key, "holds"), 25.0);
        QVERIFY2(t.at(key, "mae_backbone_mm") > 1.0, qPrintable(key));
        QVERIFY(t.at(key, "mae_tip_mm") > t.at(key, "mae_backbone_mm"));
    }
    // The paper's scheme at the paper's n = 50 turns more than its 0.035 rad per link on the
    // inner rod's curved part beyond this outer tube: outside its envelope, every hold is left
    // out (never counted as zero).
    QCOMPARE(t.at("75,25,algorithm1,paper", "holds"), 0.0);
    QVERIFY(std::isnan(t.at("75,25,algorithm1,paper", "mae_backbone_mm")));

    // By relative rotation: with the tubes aligned (no torsion) midpoint2 agrees with the
    // Cosserat model (0.0005 mm measured); turned 45-90 deg apart it is centimetres off.
    const Table rot = readTable(out + "/table5-rotation.csv");
    QCOMPARE(rot.header.join(','), QString("outer_mm,tip_g,model,scheme,relative_above_deg,"
                                           "relative_to_deg,holds,mae_backbone_mm"));
    QCOMPARE(rot.count, 4 * 5);
    double aligned = NAN, turned = NAN;
    {
        QFile f(out + "/table5-rotation.csv");
        QVERIFY(f.open(QIODevice::ReadOnly));
        for (const QString& line : QString::fromUtf8(f.readAll()).split('\n')) {
            if (line.startsWith("75,25,algorithm1,midpoint2,,0,5,")) aligned = line.section(',', 7).toDouble();
            if (line.startsWith("75,25,algorithm1,midpoint2,45,90,")) turned = line.section(',', 7).toDouble();
        }
    }
    qInfo("midpoint2: aligned %.4f mm, 45-90 deg apart %.2f mm", aligned, turned);
    QVERIFY2(aligned < 0.05, qPrintable(QString::number(aligned)));
    QVERIFY2(turned > 10, qPrintable(QString::number(turned)));
}

void TestCliStudy::markerNoiseIsTheErrorFloor() {
    // With the Cosserat inverse (exact up to ~1e-3 mm, above), the error is the markers'
    // noise: for 0.235 mm per axis, the mean Euclidean error is 2 sigma sqrt(2 / pi) = 0.375 mm
    // and its std 0.158 mm. 2 x 25 holds x 15 markers = 750 errors: the mean's standard error
    // is 0.006 mm; the bound below is 5 of them.
    QTemporaryDir tmp;
    const QString out = tmp.path() + "/study";
    const CliResult r = runCli({"study", "table5", "--out", out, "--step-deg", "45", "--outer", "50",
                                "--seed", "7"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    const Table t = readTable(out + "/table5.csv");
    const double sigma = 0.235;
    double sum = 0, sumStd = 0;
    for (const char* g : {"15", "25"}) {
        const QString key = QString("50,%1,cosserat,").arg(g);
        QCOMPARE(t.at(key, "holds"), 25.0);
        sum += t.at(key, "mae_backbone_mm");
        sumStd += t.at(key, "std_backbone_mm");
    }
    const double mean = sum / 2, std = sumStd / 2;
    qInfo("cosserat mean %.4f mm (floor %.4f), std %.4f mm (%.4f)", mean, kMaxwellMean * sigma, std,
          kMaxwellStd * sigma);
    QVERIFY2(std::abs(mean - kMaxwellMean * sigma) < 0.03, qPrintable(QString::number(mean)));
    QVERIFY2(std::abs(std - kMaxwellStd * sigma) < 0.03, qPrintable(QString::number(std)));
}

void TestCliStudy::sameBytesForOneAndTwoThreads() {
    QTemporaryDir tmp;
    QByteArray csv[2], wrench[2], markers[2];
    for (int k = 0; k < 2; ++k) {
        const QString out = tmp.path() + QString("/t%1").arg(k + 1);
        const CliResult r = runCli({"study", "table5", "--out", out, "--step-deg", "45", "--outer",
                                    "100,50", "--masses", "15", "--threads", QString::number(k + 1)});
        QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
        QCOMPARE(QJsonDocument::fromJson(r.out.trimmed()).object()["threads"].toInt(), k + 1);
        csv[k] = readAll(out + "/table5.csv");
        wrench[k] = readAll(out + "/sessions/outer50-15g/wrench.csv");
        markers[k] = readAll(out + "/sessions/outer50-15g/markers.csv");
    }
    QVERIFY(csv[0].count('\n') == 9);
    QCOMPARE(csv[1], csv[0]);
    QCOMPARE(wrench[1], wrench[0]);
    QCOMPARE(markers[1], markers[0]);
}

void TestCliStudy::badOptionsAreRefused_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("message");
    QTest::newRow("no study") << QStringList{"study"} << "table5";
    QTest::newRow("unknown study") << QStringList{"study", "table6", "--out", "x"} << "unknown study";
    QTest::newRow("no out") << QStringList{"study", "table5"} << "--out DIR is required";
    QTest::newRow("step not dividing 180") << QStringList{"study", "table5", "--out", "x", "--step-deg", "7"}
                                           << "does not divide 180 deg";
    QTest::newRow("step not a number") << QStringList{"study", "table5", "--out", "x", "--step-deg", "nine"}
                                       << "expected a number of degrees";
    QTest::newRow("outer not in Table 1") << QStringList{"study", "table5", "--out", "x", "--outer", "60"}
                                          << "not an outer tube of the paper's Table 1";
    QTest::newRow("mass twice") << QStringList{"study", "table5", "--out", "x", "--masses", "15,15"}
                                << "given twice";
}

void TestCliStudy::badOptionsAreRefused() {
    QFETCH(QStringList, args);
    QFETCH(QString, message);
    const CliResult r = runCli(args);
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(QString::fromUtf8(r.err).contains(message), r.err.constData());
    QVERIFY(!QDir("x").exists());
}

void TestCliStudy::outFolderInUseIsRefused() {
    QTemporaryDir tmp;
    QFile f(tmp.path() + "/something");
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.close();
    const CliResult r = runCli({"study", "table5", "--out", tmp.path(), "--step-deg", "90"});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("exists and is not empty"), r.err.constData());
    QVERIFY(!QDir(tmp.path() + "/sessions").exists());
}

QTEST_GUILESS_MAIN(TestCliStudy)
#include "tst_cli_study.moc"
