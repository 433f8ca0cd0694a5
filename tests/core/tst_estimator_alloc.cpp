// The real-time path allocates nothing (STYLE.md; issue 2): estimate(), estimateFromSensor() and
// the wrench filter run with every heap allocation counted (a replaced global operator new) and
// Eigen's own allocations forbidden (EIGEN_RUNTIME_NO_MALLOC, set by ctr_core for every user).
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <atomic>
#include <cstdlib>
#include <new>

#include "ctr/butterworth.h"
#include "ctr/estimator.h"
#include "ctr/sample_pipeline.h"
#include "counting_new.h"
#include "test_robots.h"

using ctr::test::g_allocations;

using namespace ctr;

class TestEstimatorAlloc : public QObject {
    Q_OBJECT
private slots:
    void counterWorks();
    void estimateAllocatesNothing_data();
    void estimateAllocatesNothing();
    void filterAllocatesNothing();
    void samplePipelineAllocatesNothing();
};

void TestEstimatorAlloc::counterWorks() {
    // The test must be able to fail: a vector's growth is seen by the counter.
    const long before = g_allocations.load();
    std::vector<double> v(100);
    QVERIFY(g_allocations.load() > before);
    QCOMPARE(v.size(), size_t(100));
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
    QVERIFY(!Eigen::internal::is_malloc_allowed());
    Eigen::internal::set_is_malloc_allowed(true);
#else
    QFAIL("ctr_core must export EIGEN_RUNTIME_NO_MALLOC to its users (CTR_CORE_EIGEN_NO_MALLOC)");
#endif
}

void TestEstimatorAlloc::estimateAllocatesNothing_data() {
    QTest::addColumn<int>("robot");
    QTest::addColumn<bool>("midpoint");
    QTest::newRow("two-tube, paper") << 2 << false;
    QTest::newRow("two-tube, midpoint") << 2 << true;
    QTest::newRow("three-tube, midpoint") << 3 << true;
}

void TestEstimatorAlloc::estimateAllocatesNothing() {
    QFETCH(int, robot);
    QFETCH(bool, midpoint);
    Robot r = robot == 2 ? test::paperTwoTubeRobot(true) : test::nitinolThreeTubeRobot();
    r.sensor.p_BS = Vec3(0, 0, -0.02);
    EstimatorOptions o;
    o.scheme = midpoint ? Scheme::Midpoint : Scheme::Paper;
    EstimatorWorkspace ws(r, o);  // sizing allocates: once, before the loop
    Configuration q = Configuration::home(r.tubeCount());
    Wrench w;
    w.force = Vec3(0.02, -0.01, 0.005);
    Configuration bad = q;
    bad.beta[0] = 0.01;

    Eigen::internal::set_is_malloc_allowed(false);
    const long before = g_allocations.load();
    int ok = 0;
    for (int i = 0; i < 1000; ++i) {
        q.alpha[r.tubeCount() - 1] = 0.001 * i;  // configuration changes every sample
        q.beta[0] = -0.00001 * i;
        w.moment = Vec3(0.001 * std::sin(i), 0.002, 0.0);
        ok += estimate(r, q, w, ws).ok();
        ok += estimateFromSensor(r, q, w, ws).ok();
    }
    // Failure paths too: a rejected configuration and a NaN wrench.
    const bool rejected = !estimate(r, bad, w, ws).ok();
    Wrench nan = w;
    nan.force.x() = std::numeric_limits<double>::quiet_NaN();
    const bool nanRejected = !estimate(r, q, nan, ws).ok();
    const long allocations = g_allocations.load() - before;
    Eigen::internal::set_is_malloc_allowed(true);

    QCOMPARE(ok, 2000);
    QVERIFY(rejected && nanRejected);
    QCOMPARE(allocations, 0L);
}

void TestEstimatorAlloc::filterAllocatesNothing() {
    const ButterworthDesign design(5, 30.0, 1000.0);
    WrenchFilter filter(design);
    Eigen::internal::set_is_malloc_allowed(false);
    const long before = g_allocations.load();
    Vec6 y = Vec6::Zero();
    for (int i = 0; i < 1000; ++i) y += filter.process(Vec6::Constant(std::sin(0.01 * i)));
    filter.reset();
    y += filter.process(Vec6::Ones());
    const long allocations = g_allocations.load() - before;
    Eigen::internal::set_is_malloc_allowed(true);
    QCOMPARE(allocations, 0L);
    QVERIFY(y.allFinite());
}

void TestEstimatorAlloc::samplePipelineAllocatesNothing() {
    // Issue 9: the one per-sample unit (calibration, tare, gate, filter, Algorithm 1, own
    // weight), on good and refused samples and through a tare, allocates nothing.
    Robot r = test::paperTwoTubeRobot(true);
    r.sensor.p_BS = Vec3(0, 0, -0.02);
    SamplePipelineOptions o;
    o.filter.sampleRateHz = 1000;
    o.fullScale = FullScale{40.0, 2.0};
    SamplePipeline pipeline(r, o);
    Configuration q = Configuration::home(r.tubeCount());
    Wrench raw;
    raw.force = Vec3(0.01, 0.0, -0.2);
    pipeline.requestTare(100);

    Eigen::internal::set_is_malloc_allowed(false);
    const long before = g_allocations.load();
    int ok = 0, refused = 0, applied = 0;
    for (int i = 0; i < 2000; ++i) {
        q.alpha[1] = 0.001 * i;
        raw.moment = Vec3(0.001 * std::sin(0.01 * i), 0.002, 0.0);
        Wrench in = raw;
        if (i % 100 == 50) in.force.x() = std::numeric_limits<double>::quiet_NaN();
        if (i % 100 == 70) in.force.z() = 50.0;  // past full scale
        const PipelineSample& s = pipeline.process(in, q);
        ok += s.ok();
        refused += s.conditioned.status != EstimateStatus::Ok;
        applied += s.conditioned.tare == TareEvent::Applied;
    }
    const long allocations = g_allocations.load() - before;
    Eigen::internal::set_is_malloc_allowed(true);
    QCOMPARE(allocations, 0L);
    QCOMPARE(refused, 40);
    QCOMPARE(applied, 1);
    QCOMPARE(ok, 1960);
}

QTEST_APPLESS_MAIN(TestEstimatorAlloc)
#include "tst_estimator_alloc.moc"
