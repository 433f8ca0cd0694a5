// ctrsense-cli screenshot (issue 12, "3D view"), run as a process under Xvfb (label render) on a
// session the test records with SessionWriter, and the estimate at a session time it shows
// (ui/export/session_estimate.h) against full-length runs. The image is checked against the
// projection of the estimate at T by the same scene in process: the tubes' colours lie on it,
// and not on the estimate at another time.
#include <QFile>
#include <QGuiApplication>
#include <QImage>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QTest>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "export/session_estimate.h"
#include "test_robots.h"
#include "view3d/backbone_view.h"
#include "view3d/scene_renderer.h"

using namespace ctr;
using namespace ctr::session;

namespace {

constexpr std::int64_t kStartNs = 1'000'000'000;

struct Run {
    int exitCode = -1;
    bool normal = false;
    QByteArray out, err;
};

Run runCli(const QStringList& args, const QString& platform = {}) {
    // Qt warns on stderr without a runtime folder: give it one (mode 0700), so stderr is ours.
    static QTemporaryDir runtime;
    QProcess p;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    if (!env.contains(QStringLiteral("XDG_RUNTIME_DIR"))) env.insert(QStringLiteral("XDG_RUNTIME_DIR"), runtime.path());
    if (!platform.isEmpty()) env.insert(QStringLiteral("QT_QPA_PLATFORM"), platform);
    p.setProcessEnvironment(env);
    p.start(QStringLiteral(CTRSENSE_CLI), args);
    Run r;
    if (!p.waitForStarted(30000) || !p.waitForFinished(120000)) return r;
    r.normal = p.exitStatus() == QProcess::NormalExit;
    r.exitCode = p.exitCode();
    r.out = p.readAllStandardOutput();
    r.err = p.readAllStandardError();
    return r;
}

/// 6 s at 1 kHz (6 index blocks): a tip load that moves, the tubes turned at 3 s (alpha 0.3
/// then 2.0 rad: the bending plane turns), a tare at 1.5 s. The filter is the session's
/// default (5th order, 30 Hz).
void record(const std::string& dir) {
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startSteadyNs = kStartNs;
    info.robot = test::paperTwoTubeRobot();
    info.estimator.sampleRateHz = 1000;
    SessionWriter w(dir, info, {});
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 0.3;
    w.appendConfiguration(kStartNs, 0, q, nullptr);
    const Wrench tare{Vec3(0.002, 0, 0.001), Vec3::Zero()};
    for (std::int64_t i = 0; i < 6000; ++i) {
        WrenchSample s;
        s.sequence = i;
        s.hostNs = kStartNs + i * 1'000'000;
        s.t = w.sessionTime(s.hostNs);
        if (i == 3000) {
            q.alpha[0] = q.alpha[1] = 2.0;
            w.appendConfiguration(s.hostNs, 1, q, nullptr);
        }
        if (i == 1500) w.appendEvent(s.hostNs, "tare", "estimator", "tare applied", &tare);
        const Vec3 F(0.03 * std::sin(2 * std::numbers::pi * 2 * s.t), 0.01, -0.12);
        s.raw_S.force = F + Vec3(0, 0, -0.06);
        s.raw_S.moment = Vec3(0.02, 0.0, 0.28).cross(F);
        w.appendWrench(s);
    }
    QVERIFY(w.close());
}

bool matchesColor(QRgb px, const QColor& ref) {
    float h, s, v, rh, rs, rv;
    QColor::fromRgb(px).getHsvF(&h, &s, &v);
    ref.getHsvF(&rh, &rs, &rv);
    if (h < 0 || rh < 0) return false;
    double dh = std::abs(double(h) - double(rh)) * 360.0;
    dh = std::min(dh, 360.0 - dh);
    return dh <= 10.0 && s >= 0.45 * rs && v >= 0.15;
}

double distanceToPolyline(const QPointF& p, const QVector<QPointF>& line) {
    double best = std::numeric_limits<double>::infinity();
    for (int k = 1; k < line.size(); ++k) {
        const QPointF d = line[k] - line[k - 1];
        const double l2 = QPointF::dotProduct(d, d);
        const double t = l2 > 0 ? std::clamp(QPointF::dotProduct(p - line[k - 1], d) / l2, 0.0, 1.0) : 0.0;
        const QPointF c = line[k - 1] + t * d;
        best = std::min(best, std::hypot(p.x() - c.x(), p.y() - c.y()));
    }
    return best;
}

}  // namespace

class TestCliScreenshot : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void estimateAtTimeEqualsFullRuns();
    void screenshotShowsTheEstimateAtT();
    void transparentScreenshot();
    void robotScreenshot();
    void failedWriteLeavesNoFile();
    void usageErrors();
    void noOpenGLSaysSo();
    void videoShowsTheSceneAndThePlots();
    void reportHoldsTheViews();
    void noQt5Linked();

private:
    /// The tube pixels of `image` (either tube's colour; alpha 255 when opaqueOnly) and how many
    /// of them lie farther than the outer tube's radius + 4 px from the projection of `e`'s
    /// backbone with the front camera fitted to the image.
    void tubePixels(const QImage& image, const ui::SessionEstimate& e, int& inColour, int& off);

    QTemporaryDir m_tmp;
    std::string m_session;
    Robot m_robot;
};

void TestCliScreenshot::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_session = m_tmp.filePath("s").toStdString();
    record(m_session);
    m_robot = test::paperTwoTubeRobot();
}

void TestCliScreenshot::estimateAtTimeEqualsFullRuns() {
    Session s(m_session);
    const ReestimateSettings settings = settingsOf(s);
    QVERIFY(settings.pipeline.filter.on);
    for (const double t : {5.5, 3.2, 1.7, 0.4}) {
        const ui::SessionEstimate warm = ui::estimateAtSessionTime(s, t, settings);
        const ui::SessionEstimate full =
            ui::estimateAtSessionTime(s, t, settings, std::numeric_limits<std::size_t>::max());
        QVERIFY2(warm.ok, warm.why.c_str());
        QVERIFY(full.ok);
        QCOMPARE(full.firstRow, std::size_t{0});
        QCOMPARE(warm.sampleT, full.sampleT);
        QVERIFY(warm.sampleT <= t && warm.sampleT > t - 0.0011);
        if (t > 2.5) {
            // A bounded stretch: from at most two index blocks (2000 samples) before t.
            QVERIFY2(warm.firstRow > 0, qPrintable(QString::number(warm.firstRow)));
            QVERIFY(warm.conditioned < 2000 + 1000);
        }
        // The engine's own run from the session's start (ctr::session::reestimateAt).
        Backbone engine;
        bool engineOk = false;
        reestimateAt(s, settings, {t}, [&](std::size_t, const Backbone* b, const char*) {
            if (b) engine = *b;
            engineOk = b != nullptr;
        });
        QVERIFY(engineOk);
        QCOMPARE(full.backbone_B.count, engine.count);
        QCOMPARE(warm.backbone_B.count, engine.count);
        // From the start: the engine's arithmetic, bit for bit. Warmed from the stretch: the
        // filter settled to kWarmupTolerance (1e-10) of the wrench: the tip within 1e-9 m, the
        // filtered wrench within 1e-9 N.
        double dFull = 0, dWarm = 0;
        for (int k = 0; k < engine.count; ++k) {
            dFull = std::max(dFull, (full.backbone_B.p_B[k] - engine.p_B[k]).norm());
            dWarm = std::max(dWarm, (warm.backbone_B.p_B[k] - engine.p_B[k]).norm());
        }
        qInfo("t = %.1f s: from row %zu (%zu samples), backbone within %.3g m of the full run", t,
              warm.firstRow, warm.conditioned, dWarm);
        QCOMPARE(dFull, 0.0);
        QVERIFY2(dWarm < 1e-9, qPrintable(QString::number(dWarm)));
        QVERIFY((warm.filtered_B.force - full.filtered_B.force).norm() < 1e-9);
    }
    // Before the first sample: no estimate, said so.
    const ui::SessionEstimate none = ui::estimateAtSessionTime(s, -1.0, settings);
    QVERIFY(!none.ok);
    QCOMPARE(QString::fromStdString(none.why), QStringLiteral("no wrench sample yet"));
}

void TestCliScreenshot::tubePixels(const QImage& image, const ui::SessionEstimate& e, int& inColour, int& off) {
    ui::SceneRenderer scene;
    scene.setRobot(m_robot);
    scene.showSnapshot(e.snapshot());
    scene.setCameraPreset(ui::CameraPreset::Front, double(image.width()) / image.height());
    const Backbone& b = e.backbone_B;
    QVector<QPointF> arc;
    for (int k = 0; k < b.count; ++k) arc.push_back(scene.projectWorldPoint(worldPose(m_robot, b, k).p, image.size()));
    const Vec3 p0 = worldPose(m_robot, b, b.count / 2).p;
    const QPointF a = scene.projectWorldPoint(p0, image.size());
    const QPointF c = scene.projectWorldPoint(p0 + Vec3(0.01, 0, 0), image.size());
    const double tolerance = 0.5 * m_robot.tubes[1].outerDiameter * std::hypot(c.x() - a.x(), c.y() - a.y()) / 0.01 + 4;
    inColour = off = 0;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) {
            const QRgb px = image.pixel(x, y);
            if (qAlpha(px) != 255) continue;
            if (!matchesColor(px, ui::BackboneView::tubeColor(0)) && !matchesColor(px, ui::BackboneView::tubeColor(1)))
                continue;
            ++inColour;
            if (distanceToPolyline(QPointF(x + 0.5, y + 0.5), arc) > tolerance) ++off;
        }
}

void TestCliScreenshot::screenshotShowsTheEstimateAtT() {
    Session s(m_session);
    const ReestimateSettings settings = settingsOf(s);
    const ui::SessionEstimate e1 = ui::estimateAtSessionTime(s, 1.0, settings);
    const ui::SessionEstimate e5 = ui::estimateAtSessionTime(s, 5.5, settings);
    QVERIFY(e1.ok && e5.ok);
    QImage images[2];
    for (int i = 0; i < 2; ++i) {
        const QString out = m_tmp.filePath(QStringLiteral("shot%1.png").arg(i));
        const Run r = runCli({"screenshot", "--session", QString::fromStdString(m_session), "--time",
                              i == 0 ? "1.0" : "5.5", "--camera", "front", "--size", "800x600", "--timestamp",
                              "--out", out});
        QVERIFY2(r.normal && r.exitCode == 0, r.err.constData());
        const QJsonObject j = QJsonDocument::fromJson(r.out.trimmed()).object();
        QCOMPARE(j.value("width").toInt(), 800);
        QCOMPARE(j.value("height").toInt(), 600);
        QCOMPARE(j.value("t").toDouble(), (i == 0 ? e1 : e5).sampleT);
        QVERIFY(j.value("render_s").toDouble() > 0);
        QVERIFY(images[i].load(out));
        QCOMPARE(images[i].size(), QSize(800, 600));
    }
    // Each image shows its own estimate, not the other's (the bending plane turned at 3 s).
    int n = 0, off = 0;
    tubePixels(images[0], e1, n, off);
    QVERIFY2(n >= 500 && off <= n / 100, qPrintable(QStringLiteral("%1 of %2 off").arg(off).arg(n)));
    tubePixels(images[1], e5, n, off);
    QVERIFY2(n >= 500 && off <= n / 100, qPrintable(QStringLiteral("%1 of %2 off").arg(off).arg(n)));
    tubePixels(images[1], e1, n, off);
    QVERIFY2(off >= n / 10, qPrintable(QStringLiteral("%1 of %2 off the other estimate").arg(off).arg(n)));
}

void TestCliScreenshot::transparentScreenshot() {
    const QString out = m_tmp.filePath("alpha.png");
    const Run r = runCli({"screenshot", "--session", QString::fromStdString(m_session), "--time", "5.5", "--camera",
                          "front", "--size", "640x480", "--transparent", "--out", out});
    QVERIFY2(r.normal && r.exitCode == 0, r.err.constData());
    QImage image;
    QVERIFY(image.load(out));
    QVERIFY(image.hasAlphaChannel());
    image = image.convertToFormat(QImage::Format_ARGB32);
    int transparent = 0;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) transparent += qAlpha(image.pixel(x, y)) == 0;
    QVERIFY(transparent > image.width() * image.height() / 2);
    Session s(m_session);
    const ui::SessionEstimate e = ui::estimateAtSessionTime(s, 5.5, settingsOf(s));
    int n = 0, off = 0;
    tubePixels(image, e, n, off);  // opaque pixels only
    QVERIFY2(n >= 300 && off <= n / 100, qPrintable(QStringLiteral("%1 of %2 off").arg(off).arg(n)));
}

void TestCliScreenshot::robotScreenshot() {
    const QString out = m_tmp.filePath("robot.png");
    const Run r = runCli({"screenshot", "--robot", CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json",
                          "--config", "0,0,0,0", "--wrench", "0,0,-0.1,0,0,0", "--size", "640x360", "--scale-bar",
                          "--out", out});
    QVERIFY2(r.normal && r.exitCode == 0, r.err.constData());
    QImage image;
    QVERIFY(image.load(out));
    QCOMPARE(image.size(), QSize(640, 360));
    int tube = 0;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x)
            tube += matchesColor(image.pixel(x, y), ui::BackboneView::tubeColor(1));
    QVERIFY2(tube >= 200, qPrintable(QString::number(tube)));
}

void TestCliScreenshot::failedWriteLeavesNoFile() {
    const QString dir = m_tmp.filePath("missing");
    const Run r = runCli({"screenshot", "--session", QString::fromStdString(m_session), "--size", "320x240", "--out",
                          dir + "/x.png"});
    QVERIFY(r.normal);
    QCOMPARE(r.exitCode, 1);
    QCOMPARE(r.err.count('\n'), 1);
    QVERIFY2(r.err.contains("x.png"), r.err.constData());
    QVERIFY(!QFile::exists(dir + "/x.png"));
    // An existing file is replaced only by a complete one: a refused run leaves it alone.
    const QString keep = m_tmp.filePath("keep.png");
    {
        QFile f(keep);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("old");
    }
    const Run bad = runCli({"screenshot", "--session", QString::fromStdString(m_session), "--time", "-5", "--out", keep});
    QCOMPARE(bad.exitCode, 1);
    QVERIFY2(bad.err.contains("no estimate at t = -5 s"), bad.err.constData());
    QFile f(keep);
    QVERIFY(f.open(QIODevice::ReadOnly));
    QCOMPARE(f.readAll(), QByteArray("old"));
}

void TestCliScreenshot::usageErrors() {
    const QString session = QString::fromStdString(m_session);
    const QString out = m_tmp.filePath("u.png");
    const QList<QStringList> cases = {
        {"screenshot", "--session", session, "--size", "4000x100", "--out", out},
        {"screenshot", "--session", session, "--size", "800", "--out", out},
        {"screenshot", "--session", session, "--camera", "oblique", "--out", out},
        {"screenshot", "--session", session, "--out", m_tmp.filePath("u.jpg")},
        {"screenshot", "--session", session, "--robot", "r.json", "--out", out},
        {"screenshot", "--session", session},
        {"screenshot", "--robot", "r.json", "--config", "0,0,0,0", "--wrench", "0,0,0,0,0,0", "--timestamp",
         "--out", out},
    };
    for (const QStringList& args : cases) {
        const Run r = runCli(args);
        QVERIFY(r.normal);
        QVERIFY2(r.exitCode == 2, qPrintable(args.join(' ') + ": " + QString::fromUtf8(r.err)));
        QCOMPARE(r.err.count('\n'), 1);
    }
    QVERIFY(!QFile::exists(out));
    const Run help = runCli({"screenshot", "--help"});
    QCOMPARE(help.exitCode, 0);
    QVERIFY(help.out.contains("overwritten"));
}

void TestCliScreenshot::noOpenGLSaysSo() {
    const QString out = m_tmp.filePath("nogl.png");
    const Run r = runCli({"screenshot", "--session", QString::fromStdString(m_session), "--out", out},
                         QStringLiteral("offscreen"));
    QVERIFY(r.normal);
    QCOMPARE(r.exitCode, 1);
    QCOMPARE(r.err.count('\n'), 1);
    QVERIFY2(r.err.contains("no OpenGL"), r.err.constData());
    QVERIFY(!QFile::exists(out));
}

namespace {
/// A little-endian 32-bit word of an AVI header at `at`.
quint32 word(const QByteArray& b, int at) {
    return quint32(quint8(b[at])) | quint32(quint8(b[at + 1])) << 8 | quint32(quint8(b[at + 2])) << 16 |
           quint32(quint8(b[at + 3])) << 24;
}
}  // namespace

void TestCliScreenshot::videoShowsTheSceneAndThePlots() {
    // Issue 12, "Headless": video of [2, 4] s at 2x and 10 fps: round(2 / 2 * 10) = 10 frames,
    // the 3D view (left half, the tubes' colours) beside the wrench plots (right half, white).
    const QString out = m_tmp.filePath("clip.avi");
    const Run r = runCli({"video", "--session", QString::fromStdString(m_session), "--from", "2", "--to", "4",
                          "--speed", "2", "--fps", "10", "--size", "640x360", "--out", out});
    QVERIFY2(r.normal && r.exitCode == 0, r.err.constData());
    const QJsonObject j = QJsonDocument::fromJson(r.out.trimmed()).object();
    QCOMPARE(j.value("frames").toInt(), 10);
    QCOMPARE(j.value("codec").toString(), QStringLiteral("MJPG"));
    QVERIFY(!QFile::exists(m_tmp.filePath("clip.tmp.avi")));
    // The AVI's main header (RIFF "AVI ", LIST "hdrl", "avih"): 100,000 us per frame, 10
    // frames, 640 x 360.
    QFile f(out);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QByteArray head = f.read(128);
    QCOMPARE(head.mid(0, 4), QByteArray("RIFF"));
    QCOMPARE(head.mid(8, 4), QByteArray("AVI "));
    QCOMPARE(head.mid(24, 4), QByteArray("avih"));
    QCOMPARE(word(head, 32), quint32{100000});
    QCOMPARE(word(head, 48), quint32{10});
    QCOMPARE(word(head, 64), quint32{640});
    QCOMPARE(word(head, 68), quint32{360});
    // Frame 5 (t = 3 s) decoded: tube pixels on the left, a white plot background on the right.
    cv::VideoCapture cap(out.toStdString(), cv::CAP_FFMPEG);
    QVERIFY(cap.isOpened());
    cv::Mat frame;
    for (int k = 0; k <= 5; ++k) QVERIFY(cap.read(frame));
    QCOMPARE(frame.cols, 640);
    QCOMPARE(frame.rows, 360);
    int tubesLeft = 0, tubesRight = 0, whiteRight = 0;
    for (int y = 0; y < frame.rows; ++y)
        for (int x = 0; x < frame.cols; ++x) {
            const cv::Vec3b px = frame.at<cv::Vec3b>(y, x);  // BGR
            const QRgb rgb = qRgb(px[2], px[1], px[0]);
            const bool tube = matchesColor(rgb, ui::BackboneView::tubeColor(0)) ||
                              matchesColor(rgb, ui::BackboneView::tubeColor(1));
            if (x < 320) tubesLeft += tube;
            else {
                tubesRight += tube;
                whiteRight += px[0] > 240 && px[1] > 240 && px[2] > 240;
            }
        }
    qInfo("video frame 5: %d tube pixels left, %d right; %d white right", tubesLeft, tubesRight, whiteRight);
    QVERIFY2(tubesLeft > 200, qPrintable(QString::number(tubesLeft)));
    QVERIFY2(whiteRight > 320 * 360 / 2, qPrintable(QString::number(whiteRight)));
    // Outside the session: refused before anything is written.
    const Run bad = runCli({"video", "--session", QString::fromStdString(m_session), "--from", "2", "--to", "40",
                            "--out", m_tmp.filePath("bad.avi")});
    QCOMPARE(bad.exitCode, 2);
    QVERIFY(!QFile::exists(m_tmp.filePath("bad.avi")));
}

void TestCliScreenshot::reportHoldsTheViews() {
    // Issue 12, "Headless": the report of the session with its two 3D views (iso and front at
    // the middle, 1200 x 900 each) and the wrench plots; pdfimages lists the two views.
    if (QStandardPaths::findExecutable("pdfimages").isEmpty() || QStandardPaths::findExecutable("pdftotext").isEmpty())
        QSKIP("pdfimages/pdftotext missing: install poppler-utils (scripts/deps.sh)");
    const QString out = m_tmp.filePath("r.pdf");
    const Run r = runCli({"report", "--session", QString::fromStdString(m_session), "--out", out});
    QVERIFY2(r.normal && r.exitCode == 0, r.err.constData());
    QVERIFY2(r.err.contains("pages"), r.err.constData());
    QProcess images;
    images.start(QStringLiteral("pdfimages"), {QStringLiteral("-list"), out});
    QVERIFY(images.waitForFinished(30000));
    const QList<QByteArray> lines = images.readAllStandardOutput().split('\n');
    int views = 0;
    for (const QByteArray& l : lines) {
        const QList<QByteArray> cells = l.simplified().split(' ');
        if (cells.size() > 4 && cells[3] == "1200" && cells[4] == "900") ++views;
    }
    QCOMPARE(views, 2);
    // Without OpenGL: the report is still written, said so, without the views.
    const QString plain = m_tmp.filePath("plain.pdf");
    const Run nogl = runCli({"report", "--session", QString::fromStdString(m_session), "--out", plain},
                            QStringLiteral("offscreen"));
    QVERIFY2(nogl.exitCode == 0, nogl.err.constData());
    QVERIFY2(nogl.err.contains("no OpenGL"), nogl.err.constData());
    QVERIFY(QFile::exists(plain));
}

void TestCliScreenshot::noQt5Linked() {
    QProcess ldd;
    ldd.start(QStringLiteral("ldd"), {QStringLiteral(CTRSENSE_CLI)});
    QVERIFY(ldd.waitForFinished(30000));
    const QByteArray text = ldd.readAllStandardOutput();
    QVERIFY(text.contains("libQt6Gui"));
    QVERIFY2(!text.contains("libQt5"), "ctrsense-cli links a Qt 5 library");
}

int main(int argc, char** argv) {
    ctr::ui::BackboneView::setDefaultSurfaceFormat();
    QGuiApplication app(argc, argv);
    TestCliScreenshot t;
    return QTest::qExec(&t, argc, argv);
}

#include "tst_cli_screenshot.moc"
