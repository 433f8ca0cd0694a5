// ctr::devices::Device, the base of every device plugin: lifecycle and its signals, open
// failures, faults reported from the device thread, drop counting, stop and join.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <atomic>
#include <chrono>
#include <memory>

#include <fcntl.h>
#include <unistd.h>

#include "ctr/devices/device.h"

using namespace ctr;
using namespace ctr::devices;

namespace {

// A device whose thread does what the test asks.
class ScriptedDevice : public Device {
public:
    enum class Body { IdleUntilStopped, SleepAnHour, PushIntoFullQueue, FaultThenRecover, Throw };

    ScriptedDevice(Body body, std::atomic<bool>* ran = nullptr, QueueCapacities caps = {})
        : Device(Capability::Wrenches, caps), m_body(body), m_ran(ran) {}
    ~ScriptedDevice() override { stop(); }

    QString kind() const override { return QStringLiteral("scripted"); }
    bool failOpen = false;
    std::atomic<int> closes{0};

protected:
    bool open(QString& error) override {
        if (failOpen) error = QStringLiteral("port /dev/null is not a sensor");
        return !failOpen;
    }
    void close() override { closes.fetch_add(1); }
    void run() override {
        switch (m_body) {
            case Body::IdleUntilStopped:
                while (!stopRequested()) sleepUnlessStopped(std::chrono::milliseconds(1));
                break;
            case Body::SleepAnHour:
                sleepUnlessStopped(std::chrono::hours(1));  // stop() must cut this short
                break;
            case Body::PushIntoFullQueue:
                for (int i = 0; i < 100; ++i) {
                    WrenchSample s;
                    s.sequence = i;
                    pushWrench(s);  // nobody pops: all but the queue's capacity are dropped
                }
                break;
            case Body::FaultThenRecover:
                reportError(QStringLiteral("scripted: link lost"), DeviceState::Reconnecting);
                sleepUnlessStopped(std::chrono::milliseconds(5));
                setState(DeviceState::Running);
                while (!stopRequested()) sleepUnlessStopped(std::chrono::milliseconds(1));
                break;
            case Body::Throw:
                throw std::runtime_error("driver exploded");
        }
        if (m_ran) m_ran->store(true);
    }

private:
    Body m_body;
    std::atomic<bool>* m_ran;
};

QueueCapacities tinyQueues() {
    QueueCapacities c;
    c.wrenches = 15;  // a ring of 16: exactly 15 fit
    return c;
}

}  // namespace

class TestDevice : public QObject {
    Q_OBJECT
private slots:
    void stateNames();
    void lifecycleSignals();
    void openFailureReported();
    void faultFromDeviceThreadIsQueued();
    void exceptionInRunBecomesError();
    void dropsCounted();
    void stopCutsSleepShort();
    void destructorWhileRunningJoins();
    void defaultsForOptionalFeatures();
    void stopInterruptsABlockedRead();
};

void TestDevice::stateNames() {
    QCOMPARE(toString(DeviceState::Stopped), "stopped");
    QCOMPARE(toString(DeviceState::Starting), "starting");
    QCOMPARE(toString(DeviceState::Running), "running");
    QCOMPARE(toString(DeviceState::Reconnecting), "reconnecting");
    QCOMPARE(toString(DeviceState::Error), "error");
}

void TestDevice::lifecycleSignals() {
    ScriptedDevice d(ScriptedDevice::Body::IdleUntilStopped);
    QSignalSpy states(&d, &Device::stateChanged);  // start() and stop() emit on this thread
    QCOMPARE(d.state(), DeviceState::Stopped);
    QVERIFY(!d.isRunning());
    QVERIFY(d.start());
    QVERIFY(d.isRunning());
    QCOMPARE(d.state(), DeviceState::Running);
    QVERIFY(d.start());  // already running: true, nothing new
    QCOMPARE(states.count(), 2);
    QCOMPARE(states.at(0).at(0).value<DeviceState>(), DeviceState::Starting);
    QCOMPARE(states.at(1).at(0).value<DeviceState>(), DeviceState::Running);
    d.stop();
    QVERIFY(!d.isRunning());
    QCOMPARE(d.state(), DeviceState::Stopped);
    QCOMPARE(states.count(), 3);
    QCOMPARE(d.closes.load(), 1);
    d.stop();  // idempotent
    QCOMPARE(d.closes.load(), 1);
    QVERIFY(d.start());  // restartable
    d.stop();
    QCOMPARE(d.closes.load(), 2);
}

void TestDevice::openFailureReported() {
    ScriptedDevice d(ScriptedDevice::Body::IdleUntilStopped);
    d.failOpen = true;
    QSignalSpy errors(&d, &Device::errorOccurred);
    QVERIFY(!d.start());
    QVERIFY(!d.isRunning());
    QCOMPARE(d.state(), DeviceState::Error);
    QCOMPARE(errors.count(), 1);
    const QString message = errors.at(0).at(0).toString();
    QCOMPARE(message, QStringLiteral("scripted: port /dev/null is not a sensor"));
    QCOMPARE(d.lastError(), message);
}

void TestDevice::faultFromDeviceThreadIsQueued() {
    ScriptedDevice d(ScriptedDevice::Body::FaultThenRecover);
    // A receiver on this thread: the device thread's signals arrive queued (QSignalSpy would
    // record them on the device thread).
    QObject receiver;
    QStringList messages;
    QList<DeviceState> states;
    connect(&d, &Device::errorOccurred, &receiver, [&](const QString& m) { messages << m; });
    connect(&d, &Device::stateChanged, &receiver, [&](DeviceState s) { states << s; });
    QVERIFY(d.start());
    QTRY_COMPARE(messages.size(), 1);
    QCOMPARE(messages.at(0), QStringLiteral("scripted: link lost"));
    QTRY_VERIFY(states.contains(DeviceState::Reconnecting));
    QTRY_COMPARE(states.last(), DeviceState::Running);
    QCOMPARE(d.lastError(), QStringLiteral("scripted: link lost"));
    d.stop();
}

void TestDevice::exceptionInRunBecomesError() {
    ScriptedDevice d(ScriptedDevice::Body::Throw);
    QObject receiver;
    QStringList messages;
    connect(&d, &Device::errorOccurred, &receiver, [&](const QString& m) { messages << m; });
    QVERIFY(d.start());
    QTRY_COMPARE(messages.size(), 1);
    QVERIFY(messages.at(0).contains("scripted: device thread failed: driver exploded"));
    QCOMPARE(d.state(), DeviceState::Error);
    QVERIFY(d.isRunning());  // until stop() joins the finished thread
    d.stop();
    QCOMPARE(d.state(), DeviceState::Stopped);
}

void TestDevice::dropsCounted() {
    std::atomic<bool> ran{false};
    ScriptedDevice d(ScriptedDevice::Body::PushIntoFullQueue, &ran, tinyQueues());
    QCOMPARE(d.wrenches().capacity(), std::size_t(15));
    QVERIFY(d.start());
    QTRY_VERIFY(ran.load());
    d.stop();
    QCOMPARE(d.drops().wrenches, std::int64_t(85));
    QCOMPARE(d.droppedSamples(), std::int64_t(85));
    QCOMPARE(d.wrenches().size(), std::size_t(15));
    WrenchSample s;
    QVERIFY(d.wrenches().tryPop(s));
    QCOMPARE(s.sequence, std::int64_t(0));  // the first ones stayed; the rest were dropped
}

void TestDevice::stopCutsSleepShort() {
    std::atomic<bool> ran{false};
    ScriptedDevice d(ScriptedDevice::Body::SleepAnHour, &ran);
    QVERIFY(d.start());
    d.stop();  // would hang for an hour (the test's timeout) if the sleep ignored stop
    QVERIFY(ran.load());
}

void TestDevice::destructorWhileRunningJoins() {
    std::atomic<bool> ran{false};
    auto d = std::make_unique<ScriptedDevice>(ScriptedDevice::Body::IdleUntilStopped, &ran);
    QVERIFY(d->start());
    QVERIFY(d->isRunning());
    d.reset();  // stops and joins: run() has returned when the destructor does
    QVERIFY(ran.load());
}

void TestDevice::defaultsForOptionalFeatures() {
    ScriptedDevice d(ScriptedDevice::Body::IdleUntilStopped);
    QVERIFY(!d.setConfigurationSetpoint(Configuration::home(2)));
    QVERIFY(!d.truthSlot());  // no Capability::Truth
    QCOMPARE(d.nominalSampleRateHz(), 0.0);
    QVERIFY(d.capabilities().testFlag(Capability::Wrenches));
    QVERIFY(!d.capabilities().testFlag(Capability::Truth));
    QCOMPARE(d.configurations().size(), std::size_t(0));
    QCOMPARE(d.markers().size(), std::size_t(0));
}

namespace {
/// Issue 9: a device whose thread blocks in read(2) on a pipe with no timeout (a serial port or
/// a socket waiting for the hardware); interrupt() makes the read return by closing the write
/// end. Without the hook stop() would wait forever.
class BlockingReadDevice : public ctr::devices::Device {
public:
    BlockingReadDevice() : Device(ctr::devices::Capability::Wrenches) {}
    ~BlockingReadDevice() override {
        stop();
        if (m_fd[0] >= 0) ::close(m_fd[0]);
        if (m_fd[1] >= 0) ::close(m_fd[1]);
    }
    QString kind() const override { return QStringLiteral("blocking"); }
    std::atomic<bool> inRead{false};
    std::atomic<bool> readReturned{false};

protected:
    bool open(QString& error) override {
        if (::pipe(m_fd) != 0) {
            error = QStringLiteral("pipe failed");
            return false;
        }
        return true;
    }
    void run() override {
        char byte = 0;
        inRead = true;
        const ssize_t n = ::read(m_fd[0], &byte, 1);  // blocks: nothing is ever written
        (void)n;
        readReturned = true;
    }
    void interrupt() override {
        // The reader sees end of file at once.
        if (m_fd[1] >= 0) {
            ::close(m_fd[1]);
            m_fd[1] = -1;
        }
    }

private:
    int m_fd[2] = {-1, -1};
};
}  // namespace

void TestDevice::stopInterruptsABlockedRead() {
    BlockingReadDevice d;
    QVERIFY(d.start());
    QTRY_VERIFY_WITH_TIMEOUT(d.inRead.load(), 10000);
    QTest::qWait(20);  // let the thread enter read(2)
    QVERIFY(!d.readReturned.load());
    const auto t0 = std::chrono::steady_clock::now();
    d.stop();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    QVERIFY(d.readReturned.load());
    QCOMPARE(d.state(), ctr::devices::DeviceState::Stopped);
    qInfo("stop() with a blocked read: %.2f ms", ms);
    QVERIFY2(ms < 50.0, qPrintable(QString::number(ms) + " ms"));
}

QTEST_GUILESS_MAIN(TestDevice)
#include "tst_device.moc"
