// Issue 12, PDF report (ui/export/report.h): a session the test records (3 s of wrench at
// 1 kHz, two configurations, 15 markers in W at 20 Hz, a tare and notes) is written as a PDF and
// read back with poppler's pdfinfo (the page count) and pdftotext (the text): the robot's tube
// lengths in mm, the estimator settings, the SHA-256 of each stream equal to one computed here
// over the whole file, the marker table's figures equal to evaluateSession's (formatted by the
// same function), the configuration range of the chosen range, the events; the injected
// painters are called with the range and the views' times. A long events list flows onto a
// further page. A failed write (missing folder, a file-size limit for a full disk), bad input
// and a cancel leave no file.

#include <QCryptographicHash>
#include <QDir>
#include <QFile>
#include <QPainter>
#include <QProcess>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>

#include <sys/resource.h>
#include <csignal>

#include <atomic>
#include <cmath>
#include <numbers>

#include "common/marker_error_figures.h"
#include "ctr/estimator.h"
#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"
#include "export/report.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
using namespace ctr::ui;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// Two configurations: q0 until 1.5 s, q1 from then on (angles unlike any other number shown).
Configuration configAt(double t) {
    Configuration q = Configuration::home(2);
    q.alpha[0] = (t < 1.5 ? 17.25 : -11.75) * kDeg;
    q.alpha[1] = (t < 1.5 ? 33.5 : 41.25) * kDeg;
    q.beta[0] = t < 1.5 ? -0.0130 : -0.0180;  // the inner tube at or behind the outer one
    q.beta[1] = t < 1.5 ? -0.0125 : -0.0175;
    return q;
}

/// The session: markers 1 mm above the unloaded shape (z of W), a growing tip load, a tare of
/// zero (so the estimate stays the unloaded model's answer to the load), `extraNotes` more notes.
std::string record(const QString& dir, int extraNotes = 0) {
    SessionInfo info;
    info.ctrsenseVersion = "test-recorder";
    info.startUtc = "2026-12-15T12:00:00.000Z";
    info.notes = "bench run for the report test";
    info.robot = test::paperTwoTubeRobot(false);
    info.rigName = "test rig";
    info.devices = {{"ati", "ati-netft://10.0.0.5", "wrench", {"wrench"}}};
    info.estimator.sampleRateHz = 1000;
    info.estimator.filterCutoffHz = 25;
    info.correspondence = defaultCorrespondence();
    const std::string path = dir.toStdString();
    SessionWriter w(path, info, {});
    std::vector<std::string> names;
    for (const auto& m : info.correspondence) names.push_back(m.name);
    const MarkerMatch match = matchMarkers(names, info.correspondence);
    EstimatorOptions unloaded;
    unloaded.gravity = false;
    EstimatorWorkspace ws(info.robot, unloaded);
    std::vector<Vec3> p_W;
    for (int i = 0; i < 3000; ++i) {
        const double t = i * 1e-3;
        const std::int64_t ns = std::int64_t{i} * 1'000'000;
        if (i == 0 || i == 1500) {
            w.appendConfiguration(ns, i, configAt(t), nullptr);
            if (!estimate(info.robot, configAt(t), Wrench{}, ws).ok()) return {};
            p_W = predictMarkers_W(info.robot.X_WB, ws.backbone, info.correspondence, match);
        }
        WrenchSample s;
        s.sequence = i;
        s.t = t;
        s.hostNs = ns;
        s.raw_S.force = Vec3(0.01, 0, -0.02 - 1e-5 * i);
        w.appendWrench(s);
        if (i % 50 == 25) {
            MarkerFrame f;
            f.hostNs = ns;
            f.count = 15;
            for (std::size_t k = 0; k < 15; ++k) f.p_W[k] = p_W[k] + Vec3(0, 0, 1e-3);
            w.appendMarkers(f);
        }
        if (i == 500) {
            const Wrench zero;
            w.appendEvent(ns, "tare", "gui", "tare applied", &zero);
        }
        if (i == 2200) w.appendEvent(ns, "note", "operator", "pushed the tip with a probe");
    }
    for (int k = 0; k < extraNotes; ++k)
        w.appendEvent(std::int64_t{2900 + k % 90} * 1'000'000, "note", "operator", "note number " + std::to_string(k));
    w.close();
    return path;
}

QByteArray sha256Of(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) return {};
    return QCryptographicHash::hash(f.readAll(), QCryptographicHash::Sha256).toHex();
}

QString run(const QString& tool, const QStringList& args) {
    QProcess p;
    p.start(tool, args);
    if (!p.waitForFinished(30000) || p.exitCode() != 0) return {};
    return QString::fromUtf8(p.readAllStandardOutput());
}

int pdfPages(const QString& pdf) {
    const QString info = run("pdfinfo", {pdf});
    for (const QString& line : info.split('\n'))
        if (line.startsWith("Pages:")) return line.mid(6).trimmed().toInt();
    return -1;
}

/// The document's text with runs of white space as one space (pdftotext wraps lines).
QString pdfText(const QString& pdf, int page = 0) {
    QStringList args;
    if (page > 0) args << "-f" << QString::number(page) << "-l" << QString::number(page);
    args << pdf << "-";
    return run("pdftotext", args).simplified();
}

QStringList files(const QString& dir) { return QDir(dir).entryList(QDir::Files | QDir::Hidden | QDir::NoDotAndDotDot); }

struct Painters {
    std::vector<std::pair<double, ReportCamera>> views;
    std::vector<std::pair<double, double>> plots;
};

ReportRequest requestFor(const QString& session, const QString& out, Painters& calls) {
    ReportRequest r;
    r.sessionDir = session;
    r.outPath = out;
    r.ctrsenseVersion = "9.8.7-test";
    r.viewPixels = QSize(320, 240);
    r.scene = [&calls](double t, ReportCamera c, QSize size) {
        calls.views.push_back({t, c});
        QImage img(size, QImage::Format_RGB32);
        img.fill(c == ReportCamera::Iso ? Qt::darkCyan : Qt::darkYellow);
        return img;
    };
    r.wrenchPlots = [&calls](QPainter& p, const QRectF& area, double t0, double t1) {
        calls.plots.push_back({t0, t1});
        p.drawRect(area);
        p.drawText(area, Qt::AlignCenter, "WRENCHPLOTMARK");
    };
    return r;
}

}  // namespace

class TestReport : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void wholeSession();
    void rangeAndViews();
    void longTablesFlow();
    void failuresLeaveNoFile();
    void cancelLeavesNoFile();

private:
    QTemporaryDir m_tmp;
    QString m_session;
};

void TestReport::initTestCase() {
    if (QStandardPaths::findExecutable("pdftotext").isEmpty() || QStandardPaths::findExecutable("pdfinfo").isEmpty())
        QSKIP("pdftotext/pdfinfo missing: install poppler-utils (scripts/deps.sh)");
    m_session = m_tmp.filePath("session-a");
    QVERIFY(!record(m_session).empty());
}

void TestReport::wholeSession() {
    Painters calls;
    const QString out = m_tmp.filePath("whole.pdf");
    QString error;
    ReportSummary summary;
    std::vector<std::size_t> progress;
    RunControl control;
    control.progress = [&](std::size_t done, std::size_t total) {
        QCOMPARE(total, std::size_t{1000});
        progress.push_back(done);
    };
    QVERIFY2(writeSessionReport(requestFor(m_session, out, calls), control, &error, &summary), qPrintable(error));
    QVERIFY(!progress.empty());
    QCOMPARE(progress.back(), std::size_t{1000});
    QVERIFY(std::is_sorted(progress.begin(), progress.end()));

    // Pages: what the writer counted, as poppler reads the file; every page has its footer.
    const int pages = pdfPages(out);
    QVERIFY2(pages >= 3, qPrintable(QString::number(pages)));
    QCOMPARE(pages, summary.pages);
    for (int p = 1; p <= pages; ++p) QVERIFY2(pdfText(out, p).contains(QString("page %1").arg(p)), qPrintable(QString::number(p)));

    const QString text = pdfText(out);
    // Identity, versions and notes.
    QVERIFY(text.contains("2026-12-15T12:00:00.000Z"));
    QVERIFY(text.contains("ctrsense 9.8.7-test"));
    QVERIFY(text.contains("ctrsense test-recorder"));
    QVERIFY(text.contains("bench run for the report test"));
    // The SHA-256 of every stream, as computed here over the whole file.
    for (const char* name : {kWrenchCsv, kConfigCsv, kMarkersCsv, kEventsCsv, kSessionJson}) {
        const QByteArray hex = sha256Of(m_session + "/" + name);
        QCOMPARE(hex.size(), 64);
        QVERIFY2(text.contains(QString::fromLatin1(hex)), qPrintable(name + (": " + text.mid(text.indexOf(name), 200))));
        QCOMPARE(fileSha256(m_session + "/" + name, &error).toLatin1(), hex);
    }
    // The tubes in mm (paper Table 1: 178.8 + 150 mm inner, 109.3 + 100 mm outer), E in GPa.
    for (const char* mm : {"178.80", "150.00", "328.80", "109.30", "100.00", "209.30", "2.80", "5.10", "3.40"})
        QVERIFY2(text.contains(mm), mm);
    QVERIFY(text.contains("10.470") && text.contains("6.980") && text.contains("1.700"));
    // The estimator settings of session.json.
    QVERIFY(text.contains("algorithm1"));
    QVERIFY(text.contains("midpoint2"));
    QVERIFY(text.contains("Butterworth order 5, cutoff 25 Hz"));
    QVERIFY(text.contains("1000 Hz"));
    QVERIFY(text.contains("test rig"));
    QVERIFY(text.contains("ati-netft://10.0.0.5"));
    // The configuration range over the whole session: both configurations.
    for (const char* deg : {"-11.75", "17.25", "33.50", "41.25", "-17.50", "-12.50", "-18.00", "-13.00"})
        QVERIFY2(text.contains(deg), deg);
    // The marker table: evaluateSession's figures with the session's settings, formatted alike.
    Session s(m_session.toStdString());
    const SessionEvaluation ev = evaluateSession(s, settingsOf(s), correspondenceOf(s.info()));
    QVERIFY(summary.evaluated);
    QCOMPARE(ev.t.size(), std::size_t{60});
    QCOMPARE(summary.markers.backbone_count, ev.summary.backbone_count);
    QVERIFY(ev.summary.backbone_count > 0);
    const QString mean = QString::fromStdString(formatMm(ev.summary.mae_backbone_mm));
    QVERIFY2(std::isfinite(ev.summary.mae_backbone_mm) && ev.summary.mae_backbone_mm > 0, qPrintable(mean));
    QVERIFY2(text.contains("backbone: mean " + mean + " mm"), qPrintable(mean));
    QVERIFY(text.contains(QString::fromStdString(summaryText(ev.summary)).simplified()));
    QVERIFY(text.contains("tip (m1)"));
    QVERIFY(text.contains("Marker error vs time"));
    // The events with the tare's values, the painters' marks.
    QVERIFY(text.contains("pushed the tip with a probe"));
    QVERIFY(text.contains("tare applied"));
    QVERIFY(text.contains("WRENCHPLOTMARK"));
    QCOMPARE(calls.plots.size(), std::size_t{1});
    QCOMPARE(calls.plots[0].first, 0.0);
    QCOMPARE(calls.plots[0].second, 2.999);
    // One view time (the middle) from the two default cameras.
    QCOMPARE(calls.views.size(), std::size_t{2});
    QCOMPARE(calls.views[0].first, 1.4995);
    QVERIFY(calls.views[0].second == ReportCamera::Iso && calls.views[1].second == ReportCamera::Front);
}

void TestReport::rangeAndViews() {
    Painters calls;
    const QString out = m_tmp.filePath("range.pdf");
    ReportRequest r = requestFor(m_session, out, calls);
    r.fromT = 2.0;
    r.toT = 2.5;
    r.views = {2.1, 2.4};
    QString error;
    ReportSummary summary;
    QVERIFY2(writeSessionReport(r, {}, &error, &summary), qPrintable(error));
    const QString text = pdfText(out);
    // Only q1 in the range: q0's angles are gone.
    QVERIFY(text.contains("-11.75") && text.contains("41.25"));
    QVERIFY(!text.contains("17.25") && !text.contains("33.50"));
    // The frames of [2, 2.5] s only (2.025, 2.075, ..., 2.475): 10, as evaluateSession says.
    Session s(m_session.toStdString());
    ReestimateSettings settings = settingsOf(s);
    settings.fromT = 2.0;
    settings.toT = 2.5;
    const SessionEvaluation ev = evaluateSession(s, settings, correspondenceOf(s.info()));
    QCOMPARE(ev.t.size(), std::size_t{10});
    QCOMPARE(summary.markers.samples, ev.summary.samples);
    QVERIFY(text.contains(QString::fromStdString(summaryText(ev.summary)).simplified()));
    // The note at 2.2 s is in, the tare at 0.5 s is not.
    QVERIFY(text.contains("pushed the tip with a probe"));
    QVERIFY(!text.contains("tare applied"));
    QCOMPARE(calls.plots.size(), std::size_t{1});
    QCOMPARE(calls.plots[0], (std::pair<double, double>{2.0, 2.5}));
    QCOMPARE(calls.views.size(), std::size_t{4});
    QCOMPARE(calls.views[0].first, 2.1);
    QCOMPARE(calls.views[3].first, 2.4);
    QVERIFY(text.contains("t = 2.100 s, iso camera") && text.contains("t = 2.400 s, front camera"));
}

void TestReport::longTablesFlow() {
    // 300 notes: the events table cannot fit one page; it goes on with its header repeated and
    // the last note on the last page.
    const QString session = m_tmp.filePath("session-long");
    QVERIFY(!record(session, 300).empty());
    Painters calls;
    const QString out = m_tmp.filePath("long.pdf");
    QString error;
    ReportSummary longSummary, shortSummary;
    QVERIFY2(writeSessionReport(requestFor(session, out, calls), {}, &error, &longSummary), qPrintable(error));
    QVERIFY(writeSessionReport(requestFor(m_session, m_tmp.filePath("short.pdf"), calls), {}, &error, &shortSummary));
    const int pages = pdfPages(out);
    QCOMPARE(pages, longSummary.pages);
    QVERIFY2(pages >= shortSummary.pages + 2, qPrintable(QString("%1 vs %2").arg(pages).arg(shortSummary.pages)));
    const QString lastPage = pdfText(out, pages);
    QVERIFY(lastPage.contains("t (s) kind source message"));
    QVERIFY(lastPage.contains("note number 299"));
    QVERIFY(pdfText(out, pages - 1).contains("t (s) kind source message"));
}

void TestReport::failuresLeaveNoFile() {
    Painters calls;
    QTemporaryDir tmp;
    QString error;
    // A missing folder.
    QVERIFY(!writeSessionReport(requestFor(m_session, tmp.filePath("nope/r.pdf"), calls), {}, &error));
    QVERIFY2(error.contains("nope/r.pdf: the folder does not exist"), qPrintable(error));
    // Not a session; a reversed range; a view outside the session.
    QVERIFY(!writeSessionReport(requestFor(tmp.filePath("none"), tmp.filePath("a.pdf"), calls), {}, &error));
    QVERIFY2(error.contains("none"), qPrintable(error));
    ReportRequest r = requestFor(m_session, tmp.filePath("b.pdf"), calls);
    r.fromT = 2;
    r.toT = 1;
    QVERIFY(!writeSessionReport(r, {}, &error));
    QVERIFY2(error.contains("reversed"), qPrintable(error));
    r.fromT = r.toT = std::nan("");
    r.views = {7.5};
    QVERIFY(!writeSessionReport(r, {}, &error));
    QVERIFY2(error.contains("view time 7.5 s is outside"), qPrintable(error));
    QCOMPARE(files(tmp.path()), QStringList{});
    // A full disk: a file-size limit of 16 KiB, under the PDF's size; an old report survives.
    const QString path = tmp.filePath("old.pdf");
    {
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("old report");
    }
    rlimit old{};
    QCOMPARE(getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 16 * 1024;
    QCOMPARE(setrlimit(RLIMIT_FSIZE, &small), 0);
    const bool ok = writeSessionReport(requestFor(m_session, path, calls), {}, &error);
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
    QVERIFY(!ok);
    QVERIFY2(error.startsWith(path + ": "), qPrintable(error));
    QCOMPARE(files(tmp.path()), QStringList{"old.pdf"});
    QFile f(path);
    QVERIFY(f.open(QIODevice::ReadOnly));
    QCOMPARE(f.readAll(), QByteArray("old report"));
}

void TestReport::cancelLeavesNoFile() {
    Painters calls;
    QTemporaryDir tmp;
    std::atomic<bool> cancel{false};
    RunControl control;
    control.cancel = &cancel;
    // Cancelled half-way through (at the first progress past 10 %), and before it starts.
    control.progress = [&](std::size_t done, std::size_t) {
        if (done > 100) cancel = true;
    };
    QString error;
    QVERIFY(!writeSessionReport(requestFor(m_session, tmp.filePath("c.pdf"), calls), control, &error));
    QCOMPARE(error, QString("cancelled"));
    cancel = true;
    control.progress = {};
    QVERIFY(!writeSessionReport(requestFor(m_session, tmp.filePath("d.pdf"), calls), control, &error));
    QCOMPARE(error, QString("cancelled"));
    QCOMPARE(files(tmp.path()), QStringList{});
}

QTEST_MAIN(TestReport)
#include "tst_report.moc"
