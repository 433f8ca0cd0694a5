// Issue 9, "One sample pipeline, in core": ctr::SamplePipeline against the same steps done by
// hand with the lower-level units (bit-identical), its tare against the weight and the bias it
// must remove, and its option rules. Its allocation count is in tst_estimator_alloc.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>
#include <limits>
#include <random>

#include "ctr/sample_pipeline.h"
#include "test_robots.h"

using namespace ctr;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SamplePipelineOptions defaultOptions() {
    SamplePipelineOptions o;
    o.filter.sampleRateHz = 1000;
    o.fullScale = FullScale{40.0, 2.0};
    return o;
}

/// A noisy sensor stream with a spike, a NaN and a saturated reading now and then.
Wrench reading(int i, std::mt19937& rng) {
    std::normal_distribution<double> noise(0.0, 0.002);
    Wrench w;
    w.force = Vec3(0.02 * std::sin(0.01 * i) + noise(rng), noise(rng), -0.25 + noise(rng));
    w.moment = Vec3(0.001 + 0.1 * noise(rng), 0.004 * std::cos(0.013 * i), 0.1 * noise(rng));
    if (i % 250 == 100) w.force.x() += 5.0;    // spike
    if (i % 250 == 150) w.moment.y() = kNaN;   // dropped reading
    if (i % 250 == 200) w.force.z() = -41.0;   // past full scale
    return w;
}

}  // namespace

class TestSamplePipeline : public QObject {
    Q_OBJECT
private slots:
    void processEqualsTheStepsByHand_data();
    void processEqualsTheStepsByHand();
    void parallelStageEqualsProcess();
    void tareWithoutGravityRemovesTheReading();
    void tareKeepsTheWeight();
    void tareRefusedAtAnInvalidConfiguration();
    void ownWeightForceIsTheTubesWeight();
    void baseFrameInputIsNotCalibrated();
    void optionRules();
    void deviceFlagsAreStatuses();
};

void TestSamplePipeline::processEqualsTheStepsByHand_data() {
    QTest::addColumn<bool>("filterOn");
    QTest::addColumn<int>("scheme");
    QTest::newRow("filter, midpoint2") << true << int(Scheme::Midpoint2);
    QTest::newRow("filter, midpoint") << true << int(Scheme::Midpoint);
    QTest::newRow("no filter, paper") << false << int(Scheme::Paper);
}

void TestSamplePipeline::processEqualsTheStepsByHand() {
    // The pipeline is the composition of calibration, tare, GatedFilter and estimate, in that
    // order and nothing else: equal to the last bit, statuses included, on 3000 samples.
    QFETCH(bool, filterOn);
    QFETCH(int, scheme);
    Robot robot = test::paperTwoTubeRobot(true);
    robot.sensor.p_BS = Vec3(0.001, -0.002, -0.02);
    SamplePipelineOptions o = defaultOptions();
    o.filter.on = filterOn;
    o.estimator.scheme = static_cast<Scheme>(scheme);
    SamplePipeline pipeline(robot, o);
    Wrench tare;
    tare.force = Vec3(0.003, -0.001, 0.002);
    tare.moment = Vec3(1e-4, 0, -2e-4);
    pipeline.setTare(tare);

    std::optional<ButterworthDesign> design;
    if (filterOn) design.emplace(o.filter.order, o.filter.cutoffHz, o.filter.sampleRateHz);
    GatedFilter gated(SampleGate(o.fullScale, o.gate), design);
    EstimatorWorkspace ws(robot, o.estimator);

    std::mt19937 rng(7);
    Configuration q = Configuration::home(2);
    int compared = 0, notOk = 0;
    for (int i = 0; i < 3000; ++i) {
        q.alpha[1] = 0.002 * i;
        const Wrench raw = reading(i, rng);
        const PipelineSample& s = pipeline.process(raw, q);

        const Wrench calibrated = robot.sensor.toBase(raw);
        Wrench input;
        input.force = calibrated.force - tare.force;
        input.moment = calibrated.moment - tare.moment;
        Wrench filtered;
        const EstimateStatus gate = gated.process(raw, input, filtered);
        QCOMPARE(s.conditioned.status, gate);
        if (gate != EstimateStatus::Ok) {
            QCOMPARE(s.status, gate);
            QCOMPARE(pipeline.workspace().backbone.count, 0);
            ++notOk;
            continue;
        }
        QVERIFY(s.conditioned.filtered_B.toVec6() == filtered.toVec6());
        QVERIFY(s.conditioned.input_B.toVec6() == input.toVec6());
        const EstimateResult r = estimate(robot, q, filtered, ws);
        QCOMPARE(s.status, r.status);
        QVERIFY(r.ok());
        const Backbone& b = pipeline.workspace().backbone;
        QCOMPARE(b.count, ws.backbone.count);
        for (int k = 0; k < b.count; ++k) {
            QVERIFY(b.p_B[k] == ws.backbone.p_B[k]);
            QVERIFY(b.R_B[k] == ws.backbone.R_B[k]);
        }
        ++compared;
    }
    // 12 spikes, 12 NaN, 12 saturated, refused by the gate; every other sample estimated.
    QCOMPARE(notOk, 36);
    QCOMPARE(compared, 3000 - 36);
}

void TestSamplePipeline::parallelStageEqualsProcess() {
    // condition() in order, then estimateAlgorithm1() with another workspace (what a thread of
    // an offline stream does): the same tips as process(), bit for bit.
    const Robot robot = test::paperTwoTubeRobot(true);
    SamplePipeline a(robot, defaultOptions());
    SamplePipeline b(robot, defaultOptions());
    EstimatorWorkspace other = b.makeEstimatorWorkspace();
    std::mt19937 rngA(3), rngB(3);
    Configuration q = Configuration::home(2);
    for (int i = 0; i < 1000; ++i) {
        q.alpha[0] = -0.003 * i;
        const PipelineSample& s = a.process(reading(i, rngA), q);
        const ConditionedSample& c = b.condition(reading(i, rngB), q);
        QCOMPARE(c.status, s.conditioned.status);
        if (c.status != EstimateStatus::Ok) continue;
        const EstimateResult r = b.estimateAlgorithm1(q, c.filtered_B, other);
        QCOMPARE(r.status, s.status);
        QVERIFY(other.backbone.tip_B().p == a.workspace().backbone.tip_B().p);
        QVERIFY(other.backbone.tip_B().R == a.workspace().backbone.tip_B().R);
    }
}

void TestSamplePipeline::tareWithoutGravityRemovesTheReading() {
    // No gravity in the model: the tare is the mean calibrated reading of the next n accepted
    // samples; refused samples (NaN) are not counted.
    const Robot robot = test::paperTwoTubeRobot(false);
    SamplePipelineOptions o = defaultOptions();
    o.estimator.gravity = false;
    SamplePipeline pipeline(robot, o);
    Wrench bias;
    bias.force = Vec3(0.3, -0.2, 0.5);
    bias.moment = Vec3(0.01, 0.02, -0.005);
    const Configuration q = Configuration::home(2);
    pipeline.requestTare(20);
    QVERIFY(pipeline.tareInProgress());
    int applied = -1;
    for (int i = 0; i < 30; ++i) {
        Wrench in = bias;
        if (i == 5) in.force.y() = kNaN;
        const ConditionedSample& c = pipeline.condition(in, q);
        if (c.tare == TareEvent::Applied) applied = i;
    }
    QCOMPARE(applied, 20);  // the 20th accepted sample (one NaN among the first 21)
    QVERIFY(!pipeline.tareInProgress());
    const Vec6 expected = robot.sensor.toBase(bias).toVec6();
    QVERIFY2((pipeline.tare().toVec6() - expected).norm() <= 1e-15 * expected.norm(),
             "the tare is the mean reading");
    const ConditionedSample& after = pipeline.condition(bias, q);
    QVERIFY(after.input_B.toVec6().norm() <= 1e-15);
    pipeline.clearTare();
    QVERIFY(pipeline.tare().toVec6().isZero(0));
}

void TestSamplePipeline::tareKeepsTheWeight() {
    // With gravity the tare removes the bias only: tare = mean reading - own weight at q, so
    // the input after the tare is the weight (what Algorithm 1 must see).
    const Robot robot = test::paperTwoTubeRobot(true);
    SamplePipeline pipeline(robot, defaultOptions());
    Configuration q = Configuration::home(2);
    q.alpha[1] = 1.0;
    Wrench weight;
    QVERIFY(pipeline.ownWeight(q, weight));
    QVERIFY(weight.force.norm() > 1e-4);  // a few grams of nylon
    Wrench bias;
    bias.force = Vec3(0.05, 0.02, -0.1);
    bias.moment = Vec3(0.002, -0.001, 0.0005);
    Wrench reading_B;  // in the base frame: the weight plus the bias
    reading_B.force = weight.force + bias.force;
    reading_B.moment = weight.moment + bias.moment;
    // The robot's sensor is at B with no rotation, lever arm or file tare: raw = base.
    QVERIFY(robot.sensor.toBase(reading_B).toVec6() == reading_B.toVec6());
    pipeline.requestTare(10);
    for (int i = 0; i < 10; ++i) pipeline.condition(reading_B, q);
    QVERIFY((pipeline.tare().toVec6() - bias.toVec6()).norm() <= 1e-15);
    const ConditionedSample& c = pipeline.condition(reading_B, q);
    QVERIFY((c.input_B.toVec6() - weight.toVec6()).norm() <= 1e-15);
}

void TestSamplePipeline::tareRefusedAtAnInvalidConfiguration() {
    const Robot robot = test::paperTwoTubeRobot(true);
    SamplePipeline pipeline(robot, defaultOptions());
    Wrench old;
    old.force = Vec3(0.1, 0, 0);
    pipeline.setTare(old);
    Configuration bad = Configuration::home(2);
    bad.beta[0] = 0.01;  // the inner tube's end inside the base: no shape, no weight
    pipeline.requestTare(3);
    TareEvent last = TareEvent::None;
    for (int i = 0; i < 3; ++i) last = pipeline.condition(Wrench{}, bad).tare;
    QCOMPARE(last, TareEvent::Refused);
    QVERIFY(pipeline.tare().toVec6() == old.toVec6());
    QVERIFY(!pipeline.tareInProgress());
}

void TestSamplePipeline::ownWeightForceIsTheTubesWeight() {
    // At home (beta = 0) every tube lies wholly beyond the base: the weight's force is
    // g_B sum_i rho_i A_i L_i, whatever the shape.
    for (const Robot& robot : {test::paperTwoTubeRobot(true), test::nitinolThreeTubeRobot()}) {
        SamplePipeline pipeline(robot, defaultOptions());
        double mass = 0;
        for (const Tube& t : robot.tubes) {
            const double area = M_PI / 4 *
                                (t.outerDiameter * t.outerDiameter - t.innerDiameter * t.innerDiameter);
            mass += t.density * area * t.length();
        }
        const Vec3 expected = mass * robot.gravity_B();
        Wrench weight;
        QVERIFY(pipeline.ownWeight(Configuration::home(robot.tubeCount()), weight));
        QVERIFY2((weight.force - expected).norm() <= 1e-12 * expected.norm(),
                 qPrintable(QString("force %1 N, expected %2 N")
                                .arg(weight.force.norm(), 0, 'g', 15)
                                .arg(expected.norm(), 0, 'g', 15)));
        // The moment: the weight acts away from the axis, so it has a lever arm.
        QVERIFY(weight.moment.norm() > 0);
    }
}

void TestSamplePipeline::baseFrameInputIsNotCalibrated() {
    Robot robot = test::paperTwoTubeRobot(true);
    robot.sensor.p_BS = Vec3(0, 0, -0.05);  // a lever arm that would change the moment
    SamplePipelineOptions o = defaultOptions();
    o.calibrate = false;
    SamplePipeline pipeline(robot, o);
    Wrench w;
    w.force = Vec3(0.1, 0.2, -0.3);
    w.moment = Vec3(0.01, 0, 0);
    QVERIFY(pipeline.condition(w, Configuration::home(2)).calibrated_B.toVec6() == w.toVec6());
    o.calibrate = true;
    SamplePipeline calibrating(robot, o);
    QVERIFY(calibrating.condition(w, Configuration::home(2)).calibrated_B.toVec6() ==
            robot.sensor.toBase(w).toVec6());
}

void TestSamplePipeline::optionRules() {
    const auto error = [](auto change, bool rateKnown = true) {
        SamplePipelineOptions o = defaultOptions();
        change(o);
        return QString::fromStdString(SamplePipeline::validate(o, rateKnown));
    };
    QVERIFY(error([](SamplePipelineOptions&) {}).isEmpty());
    QVERIFY(error([](SamplePipelineOptions& o) { o.filter.sampleRateHz = 0; })
                .startsWith("SamplePipelineOptions.filter.sampleRateHz"));
    QVERIFY(error([](SamplePipelineOptions& o) { o.filter.sampleRateHz = 0; }, false).isEmpty());
    QVERIFY(error([](SamplePipelineOptions& o) { o.filter.cutoffHz = 500; })
                .startsWith("SamplePipelineOptions.filter.cutoffHz"));
    QVERIFY(error([](SamplePipelineOptions& o) { o.filter.cutoffHz = 499.9; }).isEmpty());
    QVERIFY(error([](SamplePipelineOptions& o) { o.filter.cutoffHz = kNaN; })
                .startsWith("SamplePipelineOptions.filter.cutoffHz"));
    QVERIFY(error([](SamplePipelineOptions& o) { o.filter.order = 9; })
                .startsWith("SamplePipelineOptions.filter.order"));
    QVERIFY(error([](SamplePipelineOptions& o) {
                o.filter.on = false;
                o.filter.sampleRateHz = 0;
            }).isEmpty());
    QVERIFY(error([](SamplePipelineOptions& o) { o.estimator.linksPerSegment = 0; })
                .startsWith("SamplePipelineOptions.estimator.linksPerSegment"));
    QVERIFY(error([](SamplePipelineOptions& o) { o.fullScale.force = -1; })
                .startsWith("SamplePipelineOptions.gate"));
    QVERIFY(error([](SamplePipelineOptions& o) { o.gate.k = 0; })
                .startsWith("SamplePipelineOptions.gate"));
    SamplePipelineOptions bad = defaultOptions();
    bad.filter.cutoffHz = 600;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             SamplePipeline(test::paperTwoTubeRobot(), bad));
    Robot broken = test::paperTwoTubeRobot();
    broken.tubes[0].outerDiameter = -1;
    QVERIFY_THROWS_EXCEPTION(RobotError, SamplePipeline(broken, defaultOptions()));
    // Cosserat: a workspace only when asked for.
    QVERIFY(!SamplePipeline(test::paperTwoTubeRobot(), defaultOptions()).cosseratWorkspace());
    SamplePipelineOptions both = defaultOptions();
    both.model = EstimatorModel::Both;
    both.estimator.gravity = false;
    SamplePipeline withCosserat(test::paperTwoTubeRobot(), both);
    QVERIFY(withCosserat.cosseratWorkspace());
    QVERIFY(!withCosserat.cosseratOptions().gravity);  // follows the estimator's
}

void TestSamplePipeline::deviceFlagsAreStatuses() {
    // Issue 9: a sample the device flags (an axis saturated as the hardware says, an error bit)
    // gets that status, no estimate, and holds the filter like a gated sample: the stream after
    // it equals the same stream with the flagged samples' values replaced by anything at all.
    const Robot robot = test::paperTwoTubeRobot(true);
    SamplePipeline a(robot, defaultOptions());
    SamplePipeline b(robot, defaultOptions());
    std::mt19937 rngA(5), rngB(5);
    const Configuration q = Configuration::home(2);
    int saturated = 0, errors = 0;
    for (int i = 0; i < 600; ++i) {
        Wrench ra = reading(i, rngA), rb = reading(i, rngB);
        std::uint32_t flags = 0;
        if (i % 50 == 20) flags = SampleFlag::Saturated;
        if (i % 77 == 30) flags = SampleFlag::DeviceError | SampleFlag::Saturated;
        if (flags) rb.force = Vec3(1e6, -3, 7);  // whatever a flagged sample holds
        const PipelineSample& sa = a.process(ra, q, flags);
        const PipelineSample& sb = b.process(rb, q, flags);
        QCOMPARE(sa.status, sb.status);
        if (flags & SampleFlag::DeviceError) {
            QCOMPARE(sa.status, EstimateStatus::DeviceError);
            ++errors;
        } else if (flags) {
            QCOMPARE(sa.status, EstimateStatus::Saturated);
            ++saturated;
        }
        if (flags) {
            QCOMPARE(b.workspace().backbone.count, 0);
            continue;
        }
        QVERIFY(sa.conditioned.filtered_B.toVec6() == sb.conditioned.filtered_B.toVec6());
    }
    QCOMPARE(errors, 8);
    QCOMPARE(saturated, 12);
    QCOMPARE(QString(statusWord(EstimateStatus::DeviceError)), QString("device_error"));
}

QTEST_APPLESS_MAIN(TestSamplePipeline)
#include "tst_sample_pipeline.moc"
