// Tests of the replay timeline (issue 11): the overview strip's time mapping, seeking and
// scrubbing, loop selection, the bands drawn where the index says, and the transport keys.
#include <QComboBox>
#include <QLabel>
#include <QSignalSpy>
#include <QToolButton>
#include <QtTest>

#include <cmath>

#include "widgets/session_timeline.h"

using ctr::ui::SessionTimeline;
using ctr::ui::TimelineStrip;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Pixels of column x whose colour is near `c` (the band colours are drawn half transparent on
/// the light background: compare hue-ish by the dominant channel).
int bluePixels(const QImage& img, int x) {
    int n = 0;
    for (int y = 0; y < img.height(); ++y) {
        const QColor c = img.pixelColor(x, y);
        if (c.blue() > c.red() + 40 && c.blue() > c.green() + 20) ++n;
    }
    return n;
}
}  // namespace

class TestSessionTimeline : public QObject {
    Q_OBJECT

private slots:
    void mapsTimeAndSeeks();
    void shiftDragSelectsALoop();
    void bandsAreDrawnFromTheOverview();
    void keysAndButtons();
};

void TestSessionTimeline::mapsTimeAndSeeks() {
    TimelineStrip s;
    s.resize(401, 60);
    s.setOverview(10.0, 50.0, {});
    QCOMPARE(s.timeAt(0), 10.0);
    QCOMPARE(s.timeAt(400), 50.0);
    QCOMPARE(s.timeAt(100), 20.0);
    QCOMPARE(s.timeAt(-5), 10.0);   // clamped
    QCOMPARE(s.timeAt(999), 50.0);
    QCOMPARE(s.xAt(30.0), 200.0);
    QSignalSpy seek(&s, &TimelineStrip::seekRequested);
    QTest::mousePress(&s, Qt::LeftButton, {}, QPoint(100, 30));
    QCOMPARE(seek.count(), 1);
    QCOMPARE(seek.at(0).at(0).toDouble(), 20.0);
    // Scrubbing: every move while pressed seeks.
    QMouseEvent move(QEvent::MouseMove, QPointF(300, 30), QPointF(300, 30), Qt::NoButton, Qt::LeftButton,
                     Qt::NoModifier);
    QApplication::sendEvent(&s, &move);
    QCOMPARE(seek.count(), 2);
    QCOMPARE(seek.at(1).at(0).toDouble(), 40.0);
    QTest::mouseRelease(&s, Qt::LeftButton, {}, QPoint(300, 30));
}

void TestSessionTimeline::shiftDragSelectsALoop() {
    TimelineStrip s;
    s.resize(401, 60);
    s.setOverview(0.0, 4.0, {});
    QSignalSpy seek(&s, &TimelineStrip::seekRequested);
    QSignalSpy loop(&s, &TimelineStrip::loopRangeSelected);
    QTest::mousePress(&s, Qt::LeftButton, Qt::ShiftModifier, QPoint(300, 30));
    QTest::mouseRelease(&s, Qt::LeftButton, Qt::ShiftModifier, QPoint(100, 30));
    QCOMPARE(seek.count(), 0);
    QCOMPARE(loop.count(), 1);
    QCOMPARE(loop.at(0).at(0).toDouble(), 1.0);
    QCOMPARE(loop.at(0).at(1).toDouble(), 3.0);
}

void TestSessionTimeline::bandsAreDrawnFromTheOverview() {
    TimelineStrip s;
    s.resize(401, 60);
    // Four bins over [0, 4] s of fz only (third band): bins 0, 1, 3 have data, bin 2 is a gap.
    TimelineStrip::Band fz;
    fz.minMax = {{-1.0, 1.0}, {0.0, 0.5}, {kNaN, kNaN}, {-1.0, -0.5}};
    s.setOverview(0.0, 4.0, {{}, {}, fz});
    s.setCursorTime(4.0);  // the cursor out of the way, at the right edge
    const QImage img = s.grab().toImage();
    // Bin i is drawn at x = (i + 0.5) * 400 / 4.
    const int h = 60 - 6;  // 3 px margins
    QVERIFY2(std::abs(bluePixels(img, 50) - h) <= 2, qPrintable(QString::number(bluePixels(img, 50))));
    QVERIFY(std::abs(bluePixels(img, 150) - h / 4) <= 2);  // 0 .. 0.5 of [-1, 1]
    QCOMPARE(bluePixels(img, 250), 0);                     // the gap
    QVERIFY(std::abs(bluePixels(img, 350) - h / 4) <= 2);
    QCOMPARE(bluePixels(img, 20), 0);  // between bins
    // The cursor: a black line at its time.
    s.setCursorTime(1.0);
    const QImage withCursor = s.grab().toImage();
    QVERIFY(withCursor.pixelColor(100, 5).value() < 40);
}

void TestSessionTimeline::keysAndButtons() {
    SessionTimeline t;
    t.resize(600, 100);
    t.setOverview(0.0, 10.0, {});
    QSignalSpy play(&t, &SessionTimeline::playRequested), pause(&t, &SessionTimeline::pauseRequested);
    QSignalSpy step(&t, &SessionTimeline::stepRequested), jump(&t, &SessionTimeline::jumpRequested);
    QSignalSpy seek(&t, &SessionTimeline::seekRequested), speed(&t, &SessionTimeline::speedChanged);
    QTest::keyClick(&t, Qt::Key_Space);
    QCOMPARE(play.count(), 1);
    QVERIFY(t.isPlaying());
    QTest::keyClick(&t, Qt::Key_Space);
    QCOMPARE(pause.count(), 1);
    QTest::keyClick(&t, Qt::Key_Left);
    QTest::keyClick(&t, Qt::Key_Right);
    QCOMPARE(step.count(), 2);
    QCOMPARE(step.at(0).at(0).toInt(), -1);
    QCOMPARE(step.at(1).at(0).toInt(), 1);
    QTest::keyClick(&t, Qt::Key_Right, Qt::ShiftModifier);
    QCOMPARE(jump.at(0).at(0).toDouble(), 1.0);
    QTest::keyClick(&t, Qt::Key_End);
    QCOMPARE(seek.at(0).at(0).toDouble(), 10.0);
    t.findChild<QToolButton*>("timeline.start")->click();
    QCOMPARE(seek.at(1).at(0).toDouble(), 0.0);
    auto* combo = t.findChild<QComboBox*>("timeline.speed");
    QCOMPARE(combo->count(), 7);
    combo->setCurrentIndex(6);
    QCOMPARE(speed.at(0).at(0).toDouble(), 10.0);
    t.setCursorTime(2.5);
    QCOMPARE(t.findChild<QLabel*>("timeline.time")->text(), QStringLiteral("2.500 s / 10.000 s"));
}

QTEST_MAIN(TestSessionTimeline)
#include "tst_session_timeline.moc"
