// The Net F/T device's per-datagram path allocates nothing (STYLE.md, netft_device.h): while
// the loopback fake streams at 7 kHz with drops, swapped (late) records and duplicates, every
// heap allocation in the process is counted (the device thread's and the fake's too): the
// global operator new is replaced, and on glibc malloc/calloc/realloc too (Qt's QString data
// bypasses operator new). The window opens after the first samples (start() allocates, and so
// does the one message of a fault; none occurs inside the window) and meanwhile this thread only
// sleeps and pops samples into a vector reserved beforehand.
#include <QtTest>

#include <chrono>
#include <cstdlib>
#include <thread>
#include <vector>

#include "counting_malloc.h"
#include "ctr/devices/fake_netft.h"
#include "ctr/devices/netft_device.h"

using ctr::test::g_allocations;


using namespace ctr;
using namespace ctr::devices;

class TestNetFtDeviceAlloc : public QObject {
    Q_OBJECT
private slots:
    void counterWorks();
    void datagramsAllocateNothing();
};

void TestNetFtDeviceAlloc::counterWorks() {
    long before = g_allocations.load();
    std::vector<double> v(100);
    QVERIFY(g_allocations.load() > before);
    QCOMPARE(v.size(), std::size_t(100));
#ifdef CTR_COUNT_MALLOC
    before = g_allocations.load();
    const QString s = QString::number(12345678.9, 'g', 12) + QStringLiteral(" a string");
    QVERIFY(g_allocations.load() > before);  // QString's data: malloc, not operator new
    QVERIFY(!s.isEmpty());
#else
    qInfo("malloc is not counted in this build (sanitizer or not glibc): operator new only");
#endif
}

void TestNetFtDeviceAlloc::datagramsAllocateNothing() {
    FakeNetFtOptions o;
    o.rateHz = 7000;
    FakeNetFt fake(o);
    NetFtSettings s;
    s.address = QStringLiteral("127.0.0.1");
    s.port = fake.port();
    s.rateHz = 7000;
    NetFtDevice d(s);
    std::vector<WrenchSample> got;
    got.reserve(100000);
    auto drain = [&] {
        WrenchSample w;
        while (d.wrenches().tryPop(w)) got.push_back(w);
    };
    QVERIFY(d.start());
    while (got.size() < 500) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        drain();
    }
    const long before = g_allocations.load();
    const std::size_t first = got.size();
    for (int i = 0; i < 5; ++i) {
        fake.dropNext(3);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        fake.swapNext();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        fake.duplicateNext(2);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        drain();
    }
    while (got.size() < first + 5000) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        drain();
    }
    const long allocations = g_allocations.load() - before;
    const NetFtStats st = d.stats();
    d.stop();
    qInfo("%zu samples in the window, %ld allocations; lost %llu, late %llu, duplicates %llu",
          got.size() - first, allocations, static_cast<unsigned long long>(st.lost),
          static_cast<unsigned long long>(st.late), static_cast<unsigned long long>(st.duplicates));
    QCOMPARE(allocations, 0L);
    QCOMPARE(st.late, std::uint64_t{5});
    QCOMPARE(st.duplicates, std::uint64_t{10});
    QCOMPARE(st.lost, std::uint64_t{5 * 3 + 5});  // drops, and each swap's early gap
}

QTEST_APPLESS_MAIN(TestNetFtDeviceAlloc)
#include "tst_netft_device_alloc.moc"
