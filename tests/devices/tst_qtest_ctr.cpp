// tests/support/qtest_ctr.h: a failing QCOMPARE on DeviceState, MotionState, EstimateStatus and
// CosseratStatus prints both names and fails the test, where QtTest used to crash (it delete[]d
// the string literal that ctr::toString returns). Proved in a child process: this program runs
// itself with CTRSENSE_QTEST_CTR_CHILD=1, where one test function per enum does a QCOMPARE that
// must fail, and the parent checks that the child exited normally with QtTest's failure count
// as its status (never a signal), and that its output holds "Actual ...: <name>" and
// "Expected ...: <name>" for each.

#include <QProcess>
#include <QtTest>

#include <cstdlib>

#include "ctr/cosserat.h"
#include "ctr/devices/device.h"
#include "ctr/devices/drive.h"
#include "ctr/status.h"
#include "qtest_ctr.h"

using namespace ctr;
using ctr::devices::DeviceState;
using ctr::devices::MotionState;

namespace {

// volatile: the compiler must not see that the compares fail.
template <typename E>
E opaque(E e) {
    volatile int v = static_cast<int>(e);
    return static_cast<E>(v);
}

}  // namespace

/// In the child: each function fails on purpose.
class FailingCompares : public QObject {
    Q_OBJECT
private slots:
    void deviceState() { QCOMPARE(opaque(DeviceState::Stopped), DeviceState::Running); }
    void motionState() { QCOMPARE(opaque(MotionState::Alarm), MotionState::Idle); }
    void estimateStatus() {
        QCOMPARE(opaque(EstimateStatus::Outlier), EstimateStatus::Ok);
    }
    void cosseratStatus() {
        QCOMPARE(opaque(CosseratStatus::NotConverged), CosseratStatus::Converged);
    }
    // A passing compare still passes (the overload compares like QtTest's).
    void equalPasses() { QCOMPARE(opaque(DeviceState::Error), DeviceState::Error); }
};

class TestQTestCtr : public QObject {
    Q_OBJECT
private slots:
    void failingComparesPrintNames_data();
    void failingComparesPrintNames();
};

void TestQTestCtr::failingComparesPrintNames_data() {
    QTest::addColumn<QString>("function");
    QTest::addColumn<QString>("actual");
    QTest::addColumn<QString>("expected");
    QTest::newRow("DeviceState") << "deviceState" << "stopped" << "running";
    QTest::newRow("MotionState") << "motionState" << "alarm" << "idle";
    QTest::newRow("EstimateStatus") << "estimateStatus" << QString(toString(EstimateStatus::Outlier))
                                    << QString(toString(EstimateStatus::Ok));
    QTest::newRow("CosseratStatus") << "cosseratStatus"
                                    << QString(toString(CosseratStatus::NotConverged))
                                    << QString(toString(CosseratStatus::Converged));
    QTest::newRow("equal compare passes") << "equalPasses" << QString() << QString();
}

void TestQTestCtr::failingComparesPrintNames() {
    QFETCH(QString, function);
    QFETCH(QString, actual);
    QFETCH(QString, expected);
    QProcess child;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.insert("CTRSENSE_QTEST_CTR_CHILD", "1");
    child.setProcessEnvironment(env);
    child.setProcessChannelMode(QProcess::MergedChannels);
    child.start(QCoreApplication::applicationFilePath(), {function});
    QVERIFY(child.waitForFinished(30000));
    const QString out = QString::fromUtf8(child.readAll());
    // A crash (the old trap: SIGSEGV or SIGABRT from delete[] on a literal) is CrashExit.
    QCOMPARE(int(child.exitStatus()), int(QProcess::NormalExit));
    if (actual.isEmpty()) {
        QCOMPARE(child.exitCode(), 0);
        return;
    }
    QVERIFY2(child.exitCode() == 1, qPrintable(out));  // QtTest: the number of failures
    QVERIFY2(out.contains("Compared values are not the same"), qPrintable(out));
    const QRegularExpression a(QString("Actual +\\(opaque\\(.*\\)\\) *: %1\\n").arg(actual));
    const QRegularExpression e(QString("Expected +\\(.*\\) *: %1\\n").arg(expected));
    QVERIFY2(out.contains(a), qPrintable(out));
    QVERIFY2(out.contains(e), qPrintable(out));
}

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    if (qEnvironmentVariableIsSet("CTRSENSE_QTEST_CTR_CHILD")) {
        FailingCompares child;
        return QTest::qExec(&child, argc, argv);
    }
    TestQTestCtr t;
    return QTest::qExec(&t, argc, argv);
}

#include "tst_qtest_ctr.moc"
