// ctrsense-cli run as a process (label app). Expected values come from ctr_core called here on
// the same robot, configuration and wrench. The tool prints every double in its shortest
// round-trip form, so the 1e-9 tolerance (m for positions, unitless for R) only absorbs the
// text round trip of this test's own reading, never a model difference.
#include <QDir>
#include <QFile>
#include <QProcess>
#include <QRegularExpression>
#include <QTemporaryDir>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <set>
#include <vector>

#include "ctr/butterworth.h"
#include "ctr/estimator.h"
#include "cli_process.h"
#include "ctr/robot.h"
#include "ctr/sample_gate.h"

using namespace ctr;
using ctr::test::CliResult;
using ctr::test::resourceRobot;
using ctr::test::runCli;

namespace {

constexpr double kTol = 1e-9;
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// %.17g: the tool reads back exactly the double this test holds.
QString num(double v) {
    if (!std::isfinite(v)) return QString();  // a missing value is an empty cell
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return QString::fromLatin1(buf);
}

QString numList(const std::vector<double>& values) {
    QStringList items;
    for (double v : values) items << num(v);
    return items.join(QLatin1Char(','));
}

bool writeFile(const QString& path, const QByteArray& text) {
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate)) return false;
    return f.write(text) == text.size();
}

QByteArray readFile(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
}

struct CsvText {
    QList<QByteArray> header;
    QList<QList<QByteArray>> rows;
};

CsvText splitCsv(const QByteArray& text) {
    CsvText t;
    for (const QByteArray& line : text.split('\n')) {
        if (line.isEmpty()) continue;
        if (t.header.isEmpty()) {
            t.header = line.split(',');
        } else {
            t.rows.push_back(line.split(','));
        }
    }
    return t;
}

/// Configuration and wrench from plain SI lists (the forms the tool documents as SI).
Configuration configFrom(const QString& text, int tubes) {
    Configuration q = Configuration::home(tubes);
    const QStringList items = text.split(QLatin1Char(','));
    for (int i = 0; i < tubes && 2 * i + 1 < items.size(); ++i) {
        q.alpha[i] = items[2 * i].toDouble();
        q.beta[i] = items[2 * i + 1].toDouble();
    }
    return q;
}

Wrench wrenchFrom(const QString& text) {
    const QStringList items = text.split(QLatin1Char(','));
    Vec6 v = Vec6::Zero();
    for (int i = 0; i < 6 && i < items.size(); ++i) v[i] = items[i].toDouble();
    return Wrench::fromVec6(v);
}

/// Compares cells [first, first + 12) (x, y, z, r11..r33) with a pose; empty string if equal.
QString comparePose(const QList<QByteArray>& cells, int first, const Pose& X,
                    const QString& where) {
    if (cells.size() < first + 12) return where + QStringLiteral(": too few cells");
    double expected[12];
    for (int i = 0; i < 3; ++i) expected[i] = X.p[i];
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) expected[3 + 3 * r + c] = X.R(r, c);
    }
    for (int k = 0; k < 12; ++k) {
        bool ok = false;
        const double v = cells[first + k].toDouble(&ok);
        if (!ok || std::abs(v - expected[k]) > kTol) {
            return QStringLiteral("%1, cell %2: got '%3', expected %4")
                .arg(where)
                .arg(first + k + 1)
                .arg(QString::fromLatin1(cells[first + k]))
                .arg(num(expected[k]));
        }
    }
    return {};
}

/// Compares a shape CSV with a backbone (in B, or mapped to W with the robot's base pose).
QString compareShape(const QByteArray& csv, const Robot& robot, const Backbone& b, bool world) {
    const CsvText t = splitCsv(csv);
    if (t.header.join(',') != "s,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33")
        return QStringLiteral("header: ") + QString::fromLatin1(t.header.join(','));
    if (t.rows.size() != b.count)
        return QStringLiteral("%1 rows, expected %2 joints").arg(t.rows.size()).arg(b.count);
    for (int i = 0; i < b.count; ++i) {
        const QList<QByteArray>& cells = t.rows[i];
        if (cells.size() != 13) return QStringLiteral("row %1: %2 cells").arg(i).arg(cells.size());
        if (std::abs(cells[0].toDouble() - b.s[i]) > kTol)
            return QStringLiteral("row %1: s = %2").arg(i).arg(QString::fromLatin1(cells[0]));
        const Pose X = world ? worldPose(robot, b, i) : b.pose_B(i);
        const QString e = comparePose(cells, 1, X, QStringLiteral("joint %1").arg(i));
        if (!e.isEmpty()) return e;
    }
    return {};
}

/// Largest difference between two CSV texts of the same shape, cell by cell (inf if they differ
/// in shape or a cell is not a number).
double maxCellDifference(const QByteArray& a, const QByteArray& b) {
    const CsvText ta = splitCsv(a), tb = splitCsv(b);
    if (ta.header != tb.header || ta.rows.size() != tb.rows.size() || ta.rows.isEmpty())
        return std::numeric_limits<double>::infinity();
    double worst = 0;
    for (int i = 0; i < ta.rows.size(); ++i) {
        if (ta.rows[i].size() != tb.rows[i].size()) return std::numeric_limits<double>::infinity();
        for (int k = 0; k < ta.rows[i].size(); ++k) {
            bool okA = false, okB = false;
            const double va = ta.rows[i][k].toDouble(&okA), vb = tb.rows[i][k].toDouble(&okB);
            if (!okA || !okB) return std::numeric_limits<double>::infinity();
            worst = std::max(worst, std::abs(va - vb));
        }
    }
    return worst;
}

/// The two example tubes (robot-paper-two-tube.json) followed by `extra` JSON members.
QByteArray twoTubeJson(const QByteArray& extra) {
    QByteArray json = R"({
  "name": "two-tube test robot",
  "tubes": [
    {"name": "inner rod", "outer_diameter": 0.0028, "inner_diameter": 0.0,
     "straight_length": 0.1788, "curved_length": 0.150, "curvature": 10.47,
     "youngs_modulus": 1.7e9, "poisson_ratio": 0.35, "density": 1140},
    {"name": "outer tube", "outer_diameter": 0.0051, "inner_diameter": 0.0034,
     "straight_length": 0.1093, "curved_length": 0.100, "curvature": 6.98,
     "youngs_modulus": 1.7e9, "poisson_ratio": 0.35, "density": 1140}
  ],
)";
    json += extra;
    json += "\n  \"gravity\": [0, 0, -9.81]\n}\n";
    return json;
}

QByteArray matrixJson(const Mat3& R) {
    QStringList rows;
    for (int r = 0; r < 3; ++r)
        rows << QStringLiteral("[%1,%2,%3]").arg(num(R(r, 0)), num(R(r, 1)), num(R(r, 2)));
    return ("[" + rows.join(QLatin1Char(',')) + "]").toLatin1();
}

/// A generated stream: wrench samples at 1 kHz and a few configuration rows.
struct Stream {
    std::vector<double> t;
    std::vector<Wrench> w;
    std::vector<double> tConfig;
    std::vector<Configuration> q;
};

Stream makeStream(int samples) {
    Stream s;
    for (int i = 0; i < samples; ++i) {
        const double t = 0.001 * i;
        // Slow load changes plus a deterministic "noise" near Nyquist that the filter removes.
        const double noise = 0.004 * std::sin(2.7 * i) + 0.003 * std::sin(1.9 * i + 0.5);
        Wrench w;
        w.force = Vec3(0.05 * std::sin(2 * kPi * 3 * t) + noise, 0.03 * std::cos(2 * kPi * 2 * t),
                       0.01 - noise);
        w.moment = Vec3(0.004 + 0.002 * std::sin(2 * kPi * 5 * t), 0.006 + 0.1 * noise, -0.0005);
        s.t.push_back(t);
        s.w.push_back(w);
    }
    // The first row comes after the first samples (they must use it), one row falls exactly on a
    // sample (t_config <= t holds it from that sample on), the change is halfway.
    auto config = [](double a1, double b1, double a2, double b2) {
        Configuration q = Configuration::home(2);
        q.alpha[0] = a1;
        q.beta[0] = b1;
        q.alpha[1] = a2;
        q.beta[1] = b2;
        return q;
    };
    s.tConfig = {0.0105, 0.001 * (samples / 2), 0.001 * (samples * 3 / 4) + 0.0003};
    s.q = {config(0.3, -0.02, -0.4, -0.01), config(-0.2, -0.03, 0.8, -0.015),
           config(0.1, -0.025, 0.1, -0.005)};
    return s;
}

bool writeStream(const Stream& s, const QString& wrenchPath, const QString& configPath) {
    QByteArray w = "t,fx,fy,fz,mx,my,mz\n";
    for (std::size_t i = 0; i < s.t.size(); ++i) {
        const Vec6 v = s.w[i].toVec6();
        w += (num(s.t[i]) + "," + numList({v[0], v[1], v[2], v[3], v[4], v[5]}) + "\n").toLatin1();
    }
    QByteArray c = "t,alpha_1,beta_1,alpha_2,beta_2\n";
    for (std::size_t r = 0; r < s.tConfig.size(); ++r) {
        const Configuration& q = s.q[r];
        c += (num(s.tConfig[r]) + "," + numList({q.alpha[0], q.beta[0], q.alpha[1], q.beta[1]}) +
              "\n")
                 .toLatin1();
    }
    return writeFile(wrenchPath, w) && writeFile(configPath, c);
}

/// The configuration row in force at t, written out plainly: the last with tConfig <= t, else
/// the first.
std::size_t heldRow(const std::vector<double>& tConfig, double t) {
    std::size_t row = 0;
    for (std::size_t r = 0; r < tConfig.size(); ++r) {
        if (tConfig[r] <= t) row = r;
    }
    return row;
}

double medianStep(std::vector<double> t) {
    std::vector<double> dt;
    for (std::size_t i = 0; i + 1 < t.size(); ++i) dt.push_back(t[i + 1] - t[i]);
    std::sort(dt.begin(), dt.end());
    const std::size_t m = dt.size() / 2;
    return dt.size() % 2 ? dt[m] : 0.5 * (dt[m - 1] + dt[m]);
}

struct StreamCase {
    EstimatorOptions options;
    int filterOrder = 0;  ///< 0: no filter
    double cutoffHz = 0;
    bool world = false;
    bool sensor = false;
    FullScale fullScale;
};

/// Per-sample reference: zero-order-hold configuration, the library's gate and filter (a sample
/// that does not pass is replaced in the filter by the last one that did, as the tool
/// documents), the sensor calibration before the filter, estimate in the base frame.
struct ExpectedTip {
    EstimateStatus status;
    Pose X;
};
std::vector<ExpectedTip> expectedTips(const Robot& robot, const Stream& s, const StreamCase& c) {
    EstimatorWorkspace ws(robot, c.options);
    std::optional<ButterworthDesign> design;
    if (c.filterOrder) design.emplace(c.filterOrder, c.cutoffHz, 1.0 / medianStep(s.t));
    GatedFilter gated(SampleGate(c.fullScale), design);
    std::vector<ExpectedTip> tips;
    for (std::size_t i = 0; i < s.t.size(); ++i) {
        const Configuration& q = s.q[heldRow(s.tConfig, s.t[i])];
        const Wrench input = c.sensor ? robot.sensor.toBase(s.w[i]) : s.w[i];
        Wrench w;
        const EstimateStatus gate = gated.process(s.w[i], input, w);
        if (gate != EstimateStatus::Ok) {
            tips.push_back({gate, {}});
            continue;
        }
        const EstimateResult r = estimate(robot, q, w, ws);
        ExpectedTip tip{r.status, {}};
        if (r.ok()) {
            const int last = ws.backbone.count - 1;
            tip.X = c.world ? worldPose(robot, ws.backbone, last) : ws.backbone.pose_B(last);
        }
        tips.push_back(tip);
    }
    return tips;
}

/// Compares a tips CSV with the reference, row by row.
QString compareTips(const QByteArray& csv, const Stream& s, const std::vector<ExpectedTip>& tips) {
    const CsvText t = splitCsv(csv);
    if (t.header.join(',') != "t,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33,status")
        return QStringLiteral("header: ") + QString::fromLatin1(t.header.join(','));
    if (t.rows.size() != static_cast<int>(tips.size()))
        return QStringLiteral("%1 rows, expected %2").arg(t.rows.size()).arg(tips.size());
    for (int i = 0; i < t.rows.size(); ++i) {
        const QList<QByteArray>& cells = t.rows[i];
        const QString where = QStringLiteral("sample %1").arg(i);
        if (cells.size() != 14) return where + QStringLiteral(": %1 cells").arg(cells.size());
        if (cells[0].toDouble() != s.t[i]) return where + QStringLiteral(": t differs");
        const ExpectedTip& e = tips[static_cast<std::size_t>(i)];
        if (cells[13] != statusWord(e.status))
            return where + QStringLiteral(": status '%1'").arg(QString::fromLatin1(cells[13]));
        if (e.status == EstimateStatus::Ok) {
            const QString d = comparePose(cells, 1, e.X, where);
            if (!d.isEmpty()) return d;
        } else {
            for (int k = 1; k < 13; ++k) {
                // A failed sample has no pose: empty cells, never zeros.
                if (!cells[k].isEmpty())
                    return where + QStringLiteral(": cell %1 not empty").arg(k);
            }
        }
    }
    return {};
}

const QRegularExpression kRateLine(
    QStringLiteral("^(\\d+) samples in (\\S+) s: (\\d+) samples/s$"));

/// A stream of `samples` rows at 1 kHz with spikes and NaN cells now and then.
bool writeMixedStream(int samples, const QString& w, const QString& c) {
    Stream s = makeStream(samples);
    for (int i = 500; i < samples; i += 3001) s.w[static_cast<std::size_t>(i)].force.x() = 1e3;
    for (int i = 700; i < samples; i += 4999)
        s.w[static_cast<std::size_t>(i)].moment.y() = std::numeric_limits<double>::quiet_NaN();
    return writeStream(s, w, c);
}

}  // namespace

class TestCli : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();

    void helpAndVersion_data();
    void helpAndVersion();
    void estimateMatchesLibrary_data();
    void estimateMatchesLibrary();
    void unitSuffixes_data();
    void unitSuffixes();
    void valueForms_data();
    void valueForms();
    void worldFrame();
    void sensorFrame();
    void outWritesFile();
    void stream_data();
    void stream();
    void streamReportsFailedSamples();
    void errors_data();
    void errors();
    // Issue 8.
    void streamSpikesAreOutliers();
    void streamFullScaleSaturates();
    void singleEstimateOutsideTheEnvelopeFails();
    void writeFailuresExit1();
    void configColumnsForTubesTheRobotLacks_data();
    void configColumnsForTubesTheRobotLacks();
    void nonRegularFilesAreRefused();
    void longStreamIsStreamed();
    // Issue 9.
    void threadsGiveTheSameOutput();
    void errorsAreTheSameForAnyThreadCount();
    void sampleRateMustMatchTheStream();

private:
    QString path(const char* name) const { return m_dir.filePath(QLatin1String(name)); }

    QTemporaryDir m_dir;
    QString m_twoTube;
    QString m_threeTube;
    QString m_posed;  ///< two tubes with a base pose and a sensor calibration
};

void TestCli::initTestCase() {
    QVERIFY(QFile::exists(QStringLiteral(CTRSENSE_CLI)));
    QVERIFY(m_dir.isValid());
    m_twoTube = resourceRobot("robot-paper-two-tube.json");
    m_threeTube = resourceRobot("robot-nitinol-three-tube.json");

    const Mat3 R_WB = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    Mat3 R_BS;  // sensor turned 90 degrees about z, exactly representable
    R_BS << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    QByteArray extra = R"(  "base_pose": {"position": [0.1, -0.2, 0.3], "rotation": )";
    extra += matrixJson(R_WB) + "},\n";
    extra += R"(  "sensor": {"rotation_base_from_sensor": )" + matrixJson(R_BS) + ",\n";
    extra += "    \"translation_base_from_sensor\": [0.001, -0.002, -0.03],\n";
    extra += R"(    "tare": [0.01, -0.02, 0.03, 0.001, 0.002, -0.003]},)";
    m_posed = path("posed.json");
    QVERIFY(writeFile(m_posed, twoTubeJson(extra)));
    const Robot posed = loadRobotFile(m_posed.toStdString());  // the file must be valid
    QVERIFY(!posed.X_WB.p.isZero());

    // Files for the error rows.
    QVERIFY(writeFile(path("broken.json"), R"({"name": "broken", "tubes": [)"));
    QVERIFY(writeFile(path("w_ok.csv"),
                      "t,fx,fy,fz,mx,my,mz\n0,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n"
                      "0.002,0,0,0,0,0,0\n0.003,0,0,0,0,0,0\n"));
    QVERIFY(writeFile(path("c_ok.csv"), "t,alpha_1,beta_1,alpha_2,beta_2\n0,0,-0.02,0,-0.01\n"));
    QVERIFY(writeFile(path("w_bad_t.csv"),
                      "t,fx,fy,fz,mx,my,mz\n0,0,0,0,0,0,0\n"
                      "0.001,0,0,0,0,0,0\n0.002,0,0,0,0,0,0\n"
                      "0.0015,0,0,0,0,0,0\n"));
    QVERIFY(writeFile(path("c_bad_t.csv"),
                      "t,alpha_1,beta_1,alpha_2,beta_2\n0,0,-0.02,0,-0.01\n0,0,-0.02,0,-0.01\n"));
    QVERIFY(writeFile(path("c_missing.csv"), "t,alpha_1,beta_1,alpha_2\n0,0,-0.02,0\n"));
}

void TestCli::helpAndVersion_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("expected");
    QTest::newRow("--help") << QStringList{"--help"} << "estimate";
    QTest::newRow("-h") << QStringList{"-h"} << "Usage";
    QTest::newRow("estimate --help") << QStringList{"estimate", "--help"} << "--wrench-csv";
    QTest::newRow("estimate -h") << QStringList{"estimate", "-h"} << "--config";
    QTest::newRow("--version") << QStringList{"--version"} << "ctrsense-cli 0.";
}

void TestCli::helpAndVersion() {
    QFETCH(QStringList, args);
    QFETCH(QString, expected);
    const CliResult r = runCli(args);
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 0);
    QVERIFY2(r.out.contains(expected.toUtf8()), r.out.constData());
    QVERIFY(r.err.isEmpty());
}

void TestCli::estimateMatchesLibrary_data() {
    QTest::addColumn<QString>("robot");
    QTest::addColumn<QString>("config");  // SI
    QTest::addColumn<QString>("wrench");  // SI
    QTest::addColumn<QStringList>("extra");
    QTest::addColumn<int>("links");
    QTest::addColumn<QString>("scheme");
    QTest::addColumn<bool>("gravity");

    const QString two = resourceRobot("robot-paper-two-tube.json");
    const QString three = resourceRobot("robot-nitinol-three-tube.json");
    const QString w2 = "0.05,-0.02,0.01,0.004,0.006,-0.0005";
    QTest::newRow("two tubes, defaults")
        << two << "0.3,-0.02,-0.4,-0.01" << w2 << QStringList{} << 50 << "midpoint2" << true;
    // Fewer links turn past the paper scheme's bound (issue 8): 60 and 37 are inside it.
    QTest::newRow("two tubes, paper scheme, 60 links")
        << two << "0.3,-0.02,-0.4,-0.01" << w2 << QStringList{"--scheme", "paper", "--links", "60"}
        << 60 << "paper" << true;
    QTest::newRow("two tubes, no gravity, explicit midpoint")
        << two << "1.5,-0.05,0,-0.03"
        << "0,0,0,0,0,0" << QStringList{"--no-gravity", "--scheme", "midpoint", "--frame", "base"}
        << 50 << "midpoint" << false;
    QTest::newRow("three tubes") << three << "0.1,-0.04,0.5,-0.03,-1,-0.01"
                                 << "0.02,0.01,-0.01,0.001,-0.002,0.0001" << QStringList{} << 50
                                 << "midpoint2" << true;
    QTest::newRow("three tubes, 37 links, paper")
        << three << "0,-0.1,3.1,-0.05,-2,-0.02"
        << "-0.01,0,0.02,0,0.0005,0" << QStringList{"--links", "37", "--scheme", "paper"} << 37
        << "paper" << true;
    QTest::newRow("three tubes, midpoint2")
        << three << "0.1,-0.04,0.5,-0.03,-1,-0.01"
        << "0.02,0.01,-0.01,0.001,-0.002,0.0001" << QStringList{"--scheme", "midpoint2"} << 50
        << "midpoint2" << true;
}

void TestCli::estimateMatchesLibrary() {
    QFETCH(QString, robot);
    QFETCH(QString, config);
    QFETCH(QString, wrench);
    QFETCH(QStringList, extra);
    QFETCH(int, links);
    QFETCH(QString, scheme);
    QFETCH(bool, gravity);

    const CliResult r = runCli(
        QStringList{"estimate", "--robot", robot, "--config", config, "--wrench", wrench} + extra);
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());
    QVERIFY(r.err.isEmpty());

    const Robot model = loadRobotFile(robot.toStdString());
    EstimatorOptions o;
    o.linksPerSegment = links;
    QVERIFY(parseScheme(scheme.toStdString(), o.scheme));
    o.gravity = gravity;
    EstimatorWorkspace ws(model, o);
    const EstimateResult e =
        estimate(model, configFrom(config, model.tubeCount()), wrenchFrom(wrench), ws);
    QVERIFY(e.ok());
    QVERIFY(ws.backbone.count > links);  // at least one whole segment
    const QString diff = compareShape(r.out, model, ws.backbone, false);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
}

void TestCli::unitSuffixes_data() {
    QTest::addColumn<QString>("configUnits");
    QTest::addColumn<QString>("wrenchUnits");
    QTest::addColumn<QString>("configSi");
    QTest::addColumn<QString>("wrenchSi");
    const QString w = "0.05,-0.02,0.01,0.004,0.006,-0.0005";
    QTest::newRow("deg and mm") << "30deg,-25mm,-45deg,-12mm" << w
                                << num(30 * kPi / 180) + ",-0.025," + num(-45 * kPi / 180) +
                                       ",-0.012"
                                << w;
    QTest::newRow("rad and m") << "0.5rad,-0.025m,-0.25rad,-0.012m" << w
                               << "0.5,-0.025,-0.25,-0.012" << w;
    QTest::newRow("mixed, spaces, plus sign")
        << "+0.5, -25mm, -0.25 rad,-12 mm" << w << "0.5,-0.025,-0.25,-0.012" << w;
    QTest::newRow("wrench N, Nm, Nmm") << "0.5,-0.025,-0.25,-0.012"
                                       << "0.05N,-0.02N,0.01,4Nmm,0.006Nm,-0.5Nmm"
                                       << "0.5,-0.025,-0.25,-0.012" << w;
}

void TestCli::unitSuffixes() {
    QFETCH(QString, configUnits);
    QFETCH(QString, wrenchUnits);
    QFETCH(QString, configSi);
    QFETCH(QString, wrenchSi);
    const CliResult a = runCli(
        {"estimate", "--robot", m_twoTube, "--config", configUnits, "--wrench", wrenchUnits});
    const CliResult b =
        runCli({"estimate", "--robot", m_twoTube, "--config", configSi, "--wrench", wrenchSi});
    QVERIFY(a.ranNormally() && b.ranNormally());
    QVERIFY2(a.exitCode == 0, a.err.constData());
    QVERIFY2(b.exitCode == 0, b.err.constData());
    // deg -> rad may differ from the printed SI value in the last bit; nothing more.
    const double d = maxCellDifference(a.out, b.out);
    QVERIFY2(d <= 1e-12, qPrintable(QString::number(d)));
}

void TestCli::valueForms_data() {
    QTest::addColumn<QStringList>("args");
    const QString c = "-0.5,-0.02,0.1,-0.01";
    const QString w = "-0.01,0.02,-0.03,-0.001,0.002,-0.0003";
    QTest::newRow("--opt value") << QStringList{"--config", c, "--wrench", w};
    QTest::newRow("--opt=value") << QStringList{"--config=" + c, "--wrench=" + w};
    QTest::newRow("mixed, options reordered") << QStringList{"--wrench", w, "--config=" + c};
}

void TestCli::valueForms() {
    QFETCH(QStringList, args);
    const CliResult r = runCli(QStringList{"estimate", "--robot=" + m_twoTube} + args);
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const Robot robot = loadRobotFile(m_twoTube.toStdString());
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    QVERIFY(estimate(robot, configFrom("-0.5,-0.02,0.1,-0.01", 2),
                     wrenchFrom("-0.01,0.02,-0.03,-0.001,0.002,-0.0003"), ws)
                .ok());
    const QString diff = compareShape(r.out, robot, ws.backbone, false);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
}

void TestCli::worldFrame() {
    const QString config = "0.3,-0.02,-0.4,-0.01";
    const QString wrench = "0.05,-0.02,0.01,0.004,0.006,-0.0005";
    const CliResult world = runCli({"estimate", "--robot", m_posed, "--config", config, "--wrench",
                                    wrench, "--frame", "world"});
    const CliResult base = runCli(
        {"estimate", "--robot", m_posed, "--config", config, "--wrench", wrench, "--frame=base"});
    QVERIFY(world.ranNormally() && base.ranNormally());
    QVERIFY2(world.exitCode == 0, world.err.constData());
    QVERIFY2(base.exitCode == 0, base.err.constData());

    const Robot robot = loadRobotFile(m_posed.toStdString());
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    QVERIFY(estimate(robot, configFrom(config, 2), wrenchFrom(wrench), ws).ok());
    QString diff = compareShape(world.out, robot, ws.backbone, true);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    diff = compareShape(base.out, robot, ws.backbone, false);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    QVERIFY(maxCellDifference(world.out, base.out) > 0.05);  // the base pose is not identity
}

void TestCli::sensorFrame() {
    const QString config = "0.3,-0.02,-0.4,-0.01";
    const QString raw = "0.06,-0.03,0.04,0.005,0.008,-0.0035";
    const CliResult r = runCli({"estimate", "--robot", m_posed, "--config", config, "--wrench", raw,
                                "--wrench-frame", "sensor"});
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());

    const Robot robot = loadRobotFile(m_posed.toStdString());
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    QVERIFY(estimateFromSensor(robot, configFrom(config, 2), wrenchFrom(raw), ws).ok());
    const QString diff = compareShape(r.out, robot, ws.backbone, false);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));

    // The same numbers taken as a base-frame wrench give another shape: the calibration is used.
    const CliResult asBase =
        runCli({"estimate", "--robot", m_posed, "--config", config, "--wrench", raw});
    QCOMPARE(asBase.exitCode, 0);
    QVERIFY(maxCellDifference(r.out, asBase.out) > 1e-4);
}

void TestCli::outWritesFile() {
    const QString out = path("shape.csv");
    QFile::remove(out);
    const QStringList args{
        "estimate", "--robot",    m_threeTube, "--config", "0.1,-0.04,0.5,-0.03,-1,-0.01",
        "--wrench", "0,0,0,0,0,0"};
    const CliResult toFile = runCli(args + QStringList{"--out", out});
    QVERIFY(toFile.ranNormally());
    QVERIFY2(toFile.exitCode == 0, toFile.err.constData());
    QVERIFY(toFile.out.isEmpty());  // the shape went to the file, not to stdout
    const CliResult toStdout = runCli(args);
    QCOMPARE(toStdout.exitCode, 0);
    QVERIFY(!toStdout.out.isEmpty());
    QCOMPARE(readFile(out), toStdout.out);
}

void TestCli::stream_data() {
    QTest::addColumn<QStringList>("extra");
    QTest::addColumn<int>("filterOrder");
    QTest::addColumn<double>("cutoffHz");
    QTest::addColumn<bool>("paper");
    QTest::addColumn<bool>("world");
    QTest::addColumn<bool>("sensor");
    QTest::addColumn<bool>("gravity");
    QTest::newRow("unfiltered") << QStringList{} << 0 << 0.0 << false << false << false << true;
    QTest::newRow("filter 5,30") << QStringList{"--filter", "5,30"} << 5 << 30.0 << false << false
                                 << false << true;
    QTest::newRow("filter 2,50Hz, paper, no gravity")
        << QStringList{"--filter=2,50Hz", "--scheme", "paper", "--no-gravity"} << 2 << 50.0 << true
        << false << false << false;
    QTest::newRow("filter 5,30, sensor wrench, world frame (posed robot)")
        << QStringList{"--filter", "5,30", "--wrench-frame", "sensor", "--frame", "world"} << 5
        << 30.0 << false << true << true << true;
}

void TestCli::stream() {
    QFETCH(QStringList, extra);
    QFETCH(int, filterOrder);
    QFETCH(double, cutoffHz);
    QFETCH(bool, paper);
    QFETCH(bool, world);
    QFETCH(bool, sensor);
    QFETCH(bool, gravity);

    const Stream s = makeStream(2000);
    const QString wPath = path("stream_w.csv"), cPath = path("stream_c.csv");
    const QString tips = path("stream_tips.csv");
    QVERIFY(writeStream(s, wPath, cPath));
    QFile::remove(tips);
    const QString robotPath = (world || sensor) ? m_posed : m_twoTube;
    const CliResult r = runCli(QStringList{"estimate", "--robot", robotPath, "--wrench-csv", wPath,
                                           "--config-csv", cPath, "--out", tips} +
                               extra);
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());
    QVERIFY2(r.err.isEmpty(), r.err.constData());

    const QList<QByteArray> lines = r.out.trimmed().split('\n');
    QCOMPARE(lines.size(), 2);
    QCOMPARE(lines[0], QByteArray("0 of 2000 samples not ok"));
    const QRegularExpressionMatch m = kRateLine.match(QString::fromLatin1(lines[1]));
    QVERIFY2(m.hasMatch(), lines[1].constData());
    QCOMPARE(m.captured(1), QStringLiteral("2000"));
    QVERIFY(m.captured(3).toDouble() > 0);

    const Robot robot = loadRobotFile(robotPath.toStdString());
    StreamCase c;
    c.options.scheme = paper ? Scheme::Paper : Scheme::Midpoint2;  // midpoint2: the default
    c.options.gravity = gravity;
    c.filterOrder = filterOrder;
    c.cutoffHz = cutoffHz;
    c.world = world;
    c.sensor = sensor;
    const std::vector<ExpectedTip> expected = expectedTips(robot, s, c);
    const QByteArray text = readFile(tips);
    const QString diff = compareTips(text, s, expected);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));

    // The held configuration matters (the tip moves when it changes) and so does the filter:
    // the reference without either would not match.
    QVERIFY((expected[999].X.p - expected[1000].X.p).norm() > 1e-3);
    if (filterOrder) {
        StreamCase raw = c;
        raw.filterOrder = 0;
        const std::vector<ExpectedTip> unfiltered = expectedTips(robot, s, raw);
        double worst = 0;
        for (std::size_t i = 0; i < expected.size(); ++i)
            worst = std::max(worst, (expected[i].X.p - unfiltered[i].X.p).norm());
        QVERIFY2(worst > 1e-5, qPrintable(QString::number(worst)));
    }
}

void TestCli::streamReportsFailedSamples() {
    Stream s = makeStream(2000);
    s.w[500].force.x() = kNaN;  // written as an empty cell
    s.w[700].moment.z() = kNaN;
    // Samples 1200..1299 hold a configuration with beta_1 > 0; the row after it is valid again.
    Configuration bad = s.q[1];
    bad.beta[0] = 0.001;
    s.tConfig.insert(s.tConfig.begin() + 2, {1.2, 1.3});
    s.q.insert(s.q.begin() + 2, {bad, s.q[1]});
    const QString wPath = path("nan_w.csv"), cPath = path("nan_c.csv"), tips = path("nan_tips.csv");
    QVERIFY(writeStream(s, wPath, cPath));
    QVERIFY(readFile(wPath).contains("\n0.5,,"));  // the NaN really is an empty cell

    const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", wPath,
                                "--config-csv", cPath, "--filter", "5,30", "--out", tips});
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QList<QByteArray> lines = r.out.trimmed().split('\n');
    QCOMPARE(lines.size(), 2);
    QVERIFY2(lines[0].startsWith("102 of 2000 samples not ok (2 non_finite, "
                                 "100 invalid_configuration); first at t = 0.5 s"),
             lines[0].constData());
    QVERIFY(kRateLine.match(QString::fromLatin1(lines[1])).hasMatch());

    // Every row is still written, failed ones with their status, and the rest matches the
    // reference (whose filter also holds the last good sample in place of the NaN ones).
    StreamCase c;
    c.filterOrder = 5;
    c.cutoffHz = 30;
    const Robot robot = loadRobotFile(m_twoTube.toStdString());
    const std::vector<ExpectedTip> expected = expectedTips(robot, s, c);
    QCOMPARE(expected[500].status, EstimateStatus::NonFiniteWrench);
    QCOMPARE(expected[700].status, EstimateStatus::NonFiniteWrench);
    QCOMPARE(expected[1200].status, EstimateStatus::InvalidConfiguration);
    QCOMPARE(expected[1299].status, EstimateStatus::InvalidConfiguration);
    QCOMPARE(expected[1300].status, EstimateStatus::Ok);
    QVERIFY(expected[1999].X.p.allFinite());
    const QString diff = compareTips(readFile(tips), s, expected);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
}

void TestCli::errors_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<int>("exitCode");
    QTest::addColumn<QString>("word");

    const QString two = m_twoTube;
    const QStringList ok{"estimate",        "--robot",  two,          "--config",
                         "0,-0.02,0,-0.01", "--wrench", "0,0,0,0,0,0"};
    const QString wOk = path("w_ok.csv"), cOk = path("c_ok.csv");
    auto single = [&](const QString& config, const QString& wrench) {
        return QStringList{"estimate", "--robot", two, "--config", config, "--wrench", wrench};
    };
    auto stream = [&](const QString& w, const QString& c) {
        return QStringList{"estimate",     "--robot", two,     "--wrench-csv",      w,
                           "--config-csv", c,         "--out", path("err_tips.csv")};
    };
    const QString zero = "0,0,0,0,0,0";

    QTest::newRow("no command") << QStringList{} << 2 << "no command";
    QTest::newRow("unknown command") << QStringList{"frobnicate"} << 2 << "unknown command";
    QTest::newRow("unknown top-level option") << QStringList{"--frobnicate"} << 2 << "unknown";
    QTest::newRow("unknown option") << ok + QStringList{"--bogus"} << 2 << "unknown option";
    QTest::newRow("stray argument") << ok + QStringList{"extra"} << 2 << "unexpected argument";
    QTest::newRow("missing --robot")
        << QStringList{"estimate", "--config", "0,0,0,0", "--wrench", zero} << 2 << "--robot";
    QTest::newRow("missing value")
        << QStringList{"estimate", "--robot", two, "--config"} << 2 << "needs a value";
    QTest::newRow("missing --wrench")
        << QStringList{"estimate", "--robot", two, "--config", "0,-0.02,0,-0.01"} << 2
        << "--wrench";
    QTest::newRow("flag given a value")
        << ok + QStringList{"--no-gravity=1"} << 2 << "takes no value";
    QTest::newRow("option twice") << ok + QStringList{"--links", "5", "--links", "6"} << 2
                                  << "twice";
    QTest::newRow("missing robot file")
        << QStringList{"estimate", "--robot", path("nope.json"), "--config", "0,0,0,0",
                       "--wrench", zero}
        << 1 << "cannot open";
    QTest::newRow("malformed robot JSON")
        << QStringList{"estimate", "--robot", path("broken.json"), "--config", "0,0,0,0",
                       "--wrench", zero}
        << 1 << "JSON";
    QTest::newRow("config count") << single("0,-0.02,0", zero) << 2 << "expected 4 values";
    QTest::newRow("config count, three tubes")
        << QStringList{"estimate",        "--robot",  m_threeTube, "--config",
                       "0,-0.02,0,-0.01", "--wrench", zero}
        << 2 << "expected 6 values";
    QTest::newRow("bad number 1.2.3") << single("1.2.3,-0.02,0,-0.01", zero) << 2 << "not a number";
    QTest::newRow("empty value") << single("0,,0,-0.01", zero) << 2 << "empty value";
    QTest::newRow("5mm as alpha") << single("5mm,-0.02,0,-0.01", zero) << 2 << "angle";
    QTest::newRow("deg as beta") << single("0,-2deg,0,-0.01", zero) << 2 << "length";
    QTest::newRow("deg on a wrench value")
        << single("0,-0.02,0,-0.01", "0,0,1deg,0,0,0") << 2 << "force";
    QTest::newRow("unknown unit") << single("0,-0.02,0,-0.01", "0,0,0,0,0,3furlong") << 2
                                  << "unknown unit";
    QTest::newRow("invalid configuration names the tube")
        << single("0,0.01,0,0", zero) << 2 << "tube 1 (inner rod)";
    QTest::newRow("invalid configuration, beta order")
        << single("0,-0.01,0,-0.02", zero) << 2 << "beta_1 <= beta_2";
    QTest::newRow("--links 0") << ok + QStringList{"--links", "0"} << 2 << "--links";
    QTest::newRow("--links abc") << ok + QStringList{"--links=abc"} << 2 << "whole number";
    QTest::newRow("--scheme foo") << ok + QStringList{"--scheme", "foo"} << 2 << "--scheme";
    QTest::newRow("--frame foo") << ok + QStringList{"--frame", "foo"} << 2 << "--frame";
    QTest::newRow("--wrench-frame foo")
        << ok + QStringList{"--wrench-frame", "foo"} << 2 << "--wrench-frame";
    // Issue 8 (found by fuzz_cli): finite as written, infinite in SI.
    QTest::newRow("1e308deg") << single("1e308deg,-0.02,0,-0.01", zero) << 2 << "out of range";
    QTest::newRow("1e306kHz filter")
        << stream(wOk, cOk) + QStringList{"--filter", "5,1e306kHz"} << 2 << "out of range";
    QTest::newRow("NaN wrench") << single("0,-0.02,0,-0.01", "nan,0,0,0,0,0") << 2 << "finite";
    QTest::newRow("inf wrench") << single("0,-0.02,0,-0.01", "0,0,0,0,inf,0") << 2 << "finite";
    QTest::newRow("wrench count") << single("0,-0.02,0,-0.01", "0,0,0,0,0") << 2
                                  << "expected 6 values";
    QTest::newRow("--filter on one estimate")
        << ok + QStringList{"--filter", "5,30"} << 2 << "stream";
    QTest::newRow("stream and single mixed")
        << ok + QStringList{"--wrench-csv", wOk, "--config-csv", cOk, "--out", path("x.csv")} << 2
        << "mixed";
    QTest::newRow("stream without --out")
        << QStringList{"estimate", "--robot", two, "--wrench-csv", wOk, "--config-csv", cOk} << 2
        << "--out";
    QTest::newRow("stream without --config-csv")
        << QStringList{"estimate", "--robot", two, "--wrench-csv", wOk, "--out", path("x.csv")} << 2
        << "--config-csv";
    QTest::newRow("missing wrench CSV") << stream(path("nope.csv"), cOk) << 1 << "cannot open";
    QTest::newRow("non-monotonic t in wrench CSV names file and line")
        << stream(path("w_bad_t.csv"), cOk) << 1 << "w_bad_t.csv:5: t must be strictly increasing";
    QTest::newRow("repeated t in config CSV names file and line")
        << stream(wOk, path("c_bad_t.csv")) << 1 << "c_bad_t.csv:3:";
    QTest::newRow("config CSV missing a column")
        << stream(wOk, path("c_missing.csv")) << 1 << "beta_2";
    QTest::newRow("config CSV of another robot")
        << QStringList{"estimate",     "--robot", m_threeTube, "--wrench-csv", wOk,
                       "--config-csv", cOk,       "--out",     path("x.csv")}
        << 1 << "alpha_3";
    QTest::newRow("--filter cutoff above Nyquist")
        << stream(wOk, cOk) + QStringList{"--filter", "5,600"} << 2 << "cutoff";
    QTest::newRow("--filter order 9")
        << stream(wOk, cOk) + QStringList{"--filter", "9,30"} << 2 << "order";
    QTest::newRow("--filter one value")
        << stream(wOk, cOk) + QStringList{"--filter", "5"} << 2 << "order,cutoff";
}

void TestCli::errors() {
    QFETCH(QStringList, args);
    QFETCH(int, exitCode);
    QFETCH(QString, word);
    const CliResult r = runCli(args);
    QVERIFY2(r.ranNormally(), "the tool crashed or hung");
    QVERIFY2(r.exitCode == exitCode, qPrintable(QStringLiteral("exit code %1, stderr: %2")
                                                    .arg(r.exitCode)
                                                    .arg(QString::fromUtf8(r.err))));
    QVERIFY2(r.out.isEmpty(), r.out.constData());
    // Exactly one line, with the tool's prefix, naming the problem.
    QVERIFY2(r.err.startsWith("ctrsense-cli: "), r.err.constData());
    QVERIFY2(r.err.endsWith('\n') && r.err.count('\n') == 1, r.err.constData());
    QVERIFY2(r.err.contains(word.toUtf8()), r.err.constData());
}

void TestCli::streamSpikesAreOutliers() {
    // The issue's case: one sample with fx = 1e308 (here two: near the start and in the middle)
    // in a filtered stream made every later tip wrong by 240-300 mm, all "ok". Now both are
    // outliers, and 200 samples after each every tip is within 0.01 mm of the clean run's.
    const Stream clean = makeStream(2000);
    Stream spiked = clean;
    spiked.w[3].force.x() = 1e308;
    spiked.w[1000].force.x() = 1e308;
    const QString cw = path("spike_clean_w.csv"), cc = path("spike_clean_c.csv");
    const QString sw = path("spike_w.csv"), sc = path("spike_c.csv");
    QVERIFY(writeStream(clean, cw, cc));
    QVERIFY(writeStream(spiked, sw, sc));
    const QString ct = path("spike_clean_tips.csv"), st = path("spike_tips.csv");
    const CliResult a = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", cw,
                                "--config-csv", cc, "--filter", "5,30", "--out", ct});
    const CliResult b = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", sw,
                                "--config-csv", sc, "--filter", "5,30", "--out", st});
    QVERIFY2(a.exitCode == 0 && b.exitCode == 0, (a.err + b.err).constData());
    QVERIFY2(b.out.startsWith("2 of 2000 samples not ok (2 outlier); first at t = 0.003 s"),
             b.out.constData());
    const CsvText ta = splitCsv(readFile(ct)), tb = splitCsv(readFile(st));
    QCOMPARE(ta.rows.size(), 2000);
    QCOMPARE(tb.rows.size(), 2000);
    QCOMPARE(tb.rows[3][13], QByteArray("outlier"));
    QCOMPARE(tb.rows[1000][13], QByteArray("outlier"));
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
        if (!((i >= 203 && i < 1000) || i >= 1200)) continue;
        QCOMPARE(tb.rows[i][13], QByteArray("ok"));
        const Vec3 pa(ta.rows[i][1].toDouble(), ta.rows[i][2].toDouble(), ta.rows[i][3].toDouble());
        const Vec3 pb(tb.rows[i][1].toDouble(), tb.rows[i][2].toDouble(), tb.rows[i][3].toDouble());
        worst = std::max(worst, (pa - pb).norm());
    }
    qInfo("largest tip difference 200 samples after the spikes: %.3g mm", 1e3 * worst);
    QVERIFY(worst < 1e-5);
}

void TestCli::streamFullScaleSaturates() {
    // --full-scale 0.04,1: |fx| reaches 0.05 N in the generated stream, so some samples are
    // saturated: exactly those the library's gate flags, counted in the summary.
    const Stream s = makeStream(2000);
    const QString wPath = path("fs_w.csv"), cPath = path("fs_c.csv"), tips = path("fs_tips.csv");
    QVERIFY(writeStream(s, wPath, cPath));
    const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", wPath,
                                "--config-csv", cPath, "--full-scale", "0.04N,1000Nmm", "--out",
                                tips});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const Robot robot = loadRobotFile(m_twoTube.toStdString());
    StreamCase c;
    c.fullScale = FullScale{0.04, 1.0};
    const std::vector<ExpectedTip> expected = expectedTips(robot, s, c);
    int saturated = 0;
    for (const ExpectedTip& e : expected) saturated += e.status == EstimateStatus::Saturated;
    QVERIFY(saturated > 100);
    QVERIFY2(r.out.startsWith(QByteArray::number(saturated) + " of 2000 samples not ok (" +
                              QByteArray::number(saturated) + " saturated)"),
             r.out.constData());
    const QString diff = compareTips(readFile(tips), s, expected);
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    // Bad values are usage errors.
    for (const char* bad : {"0,1", "1", "1,-2", "nan,1", "1N,1N"}) {
        const CliResult e = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", wPath,
                                    "--config-csv", cPath, "--full-scale", bad, "--out", tips});
        QCOMPARE(e.exitCode, 2);
        QVERIFY2(e.err.contains("--full-scale"), e.err.constData());
    }
}

void TestCli::singleEstimateOutsideTheEnvelopeFails() {
    // The issue's example: 1000 N on the two-tube robot gave a tip 170 mm from the Cosserat
    // answer, exit 0. Now: exit 1, no shape, the strain named.
    const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--config", "0,0,0,0",
                                "--wrench", "1000,0,0,0,0,0"});
    QCOMPARE(r.exitCode, 1);
    QVERIFY(r.out.isEmpty());
    QVERIFY2(r.err.contains("beyond_strain") && r.err.contains("max_strain 3 %"),
             r.err.constData());
    // Five links per segment turn beyond the scheme's bound.
    const CliResult coarse = runCli({"estimate", "--robot", m_twoTube, "--config", "0,0,0,0",
                                     "--wrench", "0,0,0,0,0,0", "--links", "5"});
    QCOMPARE(coarse.exitCode, 1);
    QVERIFY2(coarse.err.contains("beyond_link_bound"), coarse.err.constData());
}

void TestCli::writeFailuresExit1() {
    // A full disk, on standard output and on --out: exit 1 with the reason.
    QProcess p;
    p.setStandardOutputFile(QStringLiteral("/dev/full"));
    p.start(QStringLiteral(CTRSENSE_CLI),
            {"estimate", "--robot", m_twoTube, "--config", "0,0,0,0", "--wrench", "0,0,0,0,0,0"});
    QVERIFY(p.waitForFinished(30000));
    QCOMPARE(p.exitCode(), 1);
    QVERIFY2(p.readAllStandardError().contains("standard output"), "stderr");
    QProcess help;
    help.setStandardOutputFile(QStringLiteral("/dev/full"));
    help.start(QStringLiteral(CTRSENSE_CLI), {"--help"});
    QVERIFY(help.waitForFinished(30000));
    QCOMPARE(help.exitCode(), 1);
    QVERIFY(help.readAllStandardError().contains("No space left on device"));

    const Stream s = makeStream(100);
    const QString wPath = path("full_w.csv"), cPath = path("full_c.csv");
    QVERIFY(writeStream(s, wPath, cPath));
    const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", wPath,
                                "--config-csv", cPath, "--out", "/dev/full"});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("/dev/full: cannot write file: No space left on device"),
             r.err.constData());
}

void TestCli::configColumnsForTubesTheRobotLacks_data() {
    QTest::addColumn<QByteArray>("header");
    QTest::newRow("beta_3") << QByteArray("t,alpha_1,beta_1,alpha_2,beta_2,beta_3");
    QTest::newRow("alpha_3") << QByteArray("t,alpha_1,beta_1,alpha_2,beta_2,alpha_3");
    QTest::newRow("alpha_0") << QByteArray("t,alpha_0,alpha_1,beta_1,alpha_2,beta_2");
    QTest::newRow("beta_12") << QByteArray("t,alpha_1,beta_1,alpha_2,beta_2,beta_12");
}

void TestCli::configColumnsForTubesTheRobotLacks() {
    QFETCH(QByteArray, header);
    const int cells = static_cast<int>(header.count(',')) + 1;
    QByteArray row = "0";
    for (int i = 1; i < cells; ++i) row += ",0";
    const QString cPath = path("extra_c.csv"), wPath = path("extra_w.csv");
    QVERIFY(writeFile(cPath, header + "\n" + row + "\n"));
    QVERIFY(writeFile(wPath, "t,fx,fy,fz,mx,my,mz\n0,0,0,0,0,0,0\n"));
    const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", wPath,
                                "--config-csv", cPath, "--out", path("extra_tips.csv")});
    QCOMPARE(r.exitCode, 1);
    const QByteArray name = header.mid(header.lastIndexOf(',') + 1);
    const QByteArray first = header.contains("alpha_0") ? QByteArray("alpha_0") : name;
    QVERIFY2(r.err.contains("'" + first + "' but the robot has 2 tubes"), r.err.constData());
}

void TestCli::nonRegularFilesAreRefused() {
    // A FIFO, /dev/zero and a directory: refused at once with the reason (a FIFO never blocks).
    const QString fifo = path("robot.fifo");
    QFile::remove(fifo);
    QCOMPARE(QProcess::execute(QStringLiteral("mkfifo"), {fifo}), 0);
    const QString w = path("w_reg.csv"), c = path("c_reg.csv");
    QVERIFY(writeStream(makeStream(10), w, c));
    struct Case {
        QStringList args;
        const char* reason;
    };
    const Case cases[] = {
        {{"estimate", "--robot", fifo, "--config", "0,0,0,0", "--wrench", "0,0,0,0,0,0"}, "FIFO"},
        {{"estimate", "--robot", "/dev/zero", "--config", "0,0,0,0", "--wrench", "0,0,0,0,0,0"},
         "character device"},
        {{"estimate", "--robot", m_dir.path(), "--config", "0,0,0,0", "--wrench", "0,0,0,0,0,0"},
         "directory"},
        {{"estimate", "--robot", m_twoTube, "--wrench-csv", fifo, "--config-csv", c, "--out",
          path("t.csv")},
         "FIFO"},
        {{"estimate", "--robot", m_twoTube, "--wrench-csv", w, "--config-csv", "/dev/zero",
          "--out", path("t.csv")},
         "character device"},
    };
    for (const Case& k : cases) {
        const CliResult r = runCli(k.args);
        QVERIFY(r.ranNormally());
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.contains(k.reason), r.err.constData());
    }
}

void TestCli::longStreamIsStreamed() {
    // 200 000 rows: the tips file has every row, in order, and the tool reports them all.
    // (Peak memory for 10 M rows is measured by bench/bench_cli_stream.sh, not here.)
    const QString wPath = path("long_w.csv"), cPath = path("long_c.csv"), tips = path("long.csv");
    {
        QFile f(wPath);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("t,fx,fy,fz,mx,my,mz\n");
        QByteArray chunk;
        for (int i = 0; i < 200000; ++i) {
            chunk += QByteArray::number(i * 1e-4, 'g', 17) + ",0.01,0,-0.2,0,0.003,0\n";
            if (chunk.size() > (1 << 20)) {
                f.write(chunk);
                chunk.clear();
            }
        }
        f.write(chunk);
    }
    QVERIFY(writeFile(cPath, "t,alpha_1,beta_1,alpha_2,beta_2\n0,0,0,1,0\n"));
    const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", wPath,
                                "--config-csv", cPath, "--filter", "5,30", "--out", tips});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    QVERIFY2(r.out.startsWith("0 of 200000 samples not ok"), r.out.constData());
    QFile f(tips);
    QVERIFY(f.open(QIODevice::ReadOnly));
    int rows = 0;
    QByteArray last;
    while (!f.atEnd()) {
        last = f.readLine();
        ++rows;
    }
    QCOMPARE(rows, 200001);
    QVERIFY(last.startsWith("19.9999"));
}

void TestCli::threadsGiveTheSameOutput() {
    // Issue 9: chunks parsed, estimated and written in parallel, filtered in order: for
    // Algorithm 1 the output is byte for byte the one-thread run's, for any thread count (40k
    // rows: five chunks of 8192, the last one partial).
    const QString w = path("threads_w.csv"), c = path("threads_c.csv");
    QVERIFY(writeMixedStream(40000, w, c));
    QByteArray reference;
    QByteArray referenceSummary;
    for (const char* threads : {"1", "2", "3", "7", "0"}) {
        const QString out = path("threads_tips.csv");
        const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", w,
                                    "--config-csv", c, "--filter", "5,30", "--scheme", "midpoint",
                                    "--threads", threads, "--out", out});
        QVERIFY2(r.exitCode == 0, r.err.constData());
        const QByteArray text = readFile(out);
        const QByteArray summary = r.out.split('\n').value(0);
        if (reference.isEmpty()) {
            reference = text;
            referenceSummary = summary;
            QCOMPARE(splitCsv(text).rows.size(), 40000);
            // The spikes (14) and NaN cells (8) are counted, not estimated.
            QVERIFY2(summary.startsWith("22 of 40000 samples not ok (8 non_finite, 14 outlier)"),
                     summary.constData());
            continue;
        }
        QVERIFY2(text == reference, threads);
        QCOMPARE(summary, referenceSummary);
    }
    // Cosserat: warm started within a chunk, cold at each chunk's first sample, so the thread
    // count does not change the result either (10k rows: two chunks).
    const QString w2 = path("threads_cw.csv"), c2 = path("threads_cc.csv");
    QVERIFY(writeMixedStream(10000, w2, c2));
    QByteArray cosserat;
    for (const char* threads : {"1", "2"}) {
        const QString out = path("threads_cosserat.csv");
        const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", w2,
                                    "--config-csv", c2, "--filter", "5,30", "--model", "cosserat",
                                    "--threads", threads, "--out", out});
        QVERIFY2(r.exitCode == 0, r.err.constData());
        if (cosserat.isEmpty())
            cosserat = readFile(out);
        else
            QVERIFY(readFile(out) == cosserat);
    }
}

void TestCli::errorsAreTheSameForAnyThreadCount() {
    // A time going backwards in the second chunk and a bad cell in the fourth: the error of the
    // earliest (the time, line 12000) whatever the number of threads.
    Stream s = makeStream(30000);
    s.t[11998] = s.t[11997];  // data row 11999 (line 12000) repeats the time before it
    const QString w = path("bad_threads_w.csv"), c = path("bad_threads_c.csv");
    QVERIFY(writeStream(s, w, c));
    QByteArray text = readFile(w);
    qsizetype at = 0;
    for (int i = 1; i < 28001; ++i) at = text.indexOf('\n', at) + 1;  // start of line 28001
    text.insert(at + 2, "x");
    QVERIFY(writeFile(w, text));
    QByteArray firstErr;
    for (const char* threads : {"1", "2", "4"}) {
        const CliResult r = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", w,
                                    "--config-csv", c, "--threads", threads, "--out",
                                    path("bad_threads_tips.csv")});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.contains("bad_threads_w.csv:12000: t must be strictly increasing"),
                 r.err.constData());
        if (firstErr.isEmpty())
            firstErr = r.err;
        else
            QCOMPARE(r.err, firstErr);
    }
}

void TestCli::sampleRateMustMatchTheStream() {
    // The filter is designed for the stream's nominal rate: --sample-rate must agree with the
    // median step (1 kHz here) within 1 %, else exit 1 naming both rates.
    const QString w = path("rate_w.csv"), c = path("rate_c.csv");
    QVERIFY(writeStream(makeStream(500), w, c));
    const auto run = [&](const char* rate) {
        return runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", w, "--config-csv", c,
                       "--filter", "5,30", "--sample-rate", rate, "--out", path("rate_tips.csv")});
    };
    const CliResult wrong = run("8000");
    QCOMPARE(wrong.exitCode, 1);
    QVERIFY2(wrong.err.contains("--sample-rate 8000 Hz") && wrong.err.contains("1000 Hz"),
             wrong.err.constData());
    QCOMPARE(run("1000").exitCode, 0);
    QCOMPARE(run("1005Hz").exitCode, 0);  // within 1 %
    QCOMPARE(run("1011").exitCode, 1);
    QCOMPARE(run("0").exitCode, 2);
    const CliResult threads = runCli({"estimate", "--robot", m_twoTube, "--wrench-csv", w,
                                      "--config-csv", c, "--threads", "-1", "--out",
                                      path("rate_tips.csv")});
    QCOMPARE(threads.exitCode, 2);
    QVERIFY2(threads.err.contains("--threads"), threads.err.constData());
}

QTEST_GUILESS_MAIN(TestCli)
#include "tst_cli.moc"
