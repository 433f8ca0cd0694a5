// Issue 9, "One sample pipeline, in core": the estimator thread (EstimatorWorker, fed by a fake
// device) and `ctrsense-cli estimate --wrench-csv` (run as a process) are two consumers of the
// one ctr::SamplePipeline. The same stream through both gives bit-identical estimates and
// statuses: calibration (a rotated sensor with a lever arm), gate (spikes, NaN), filter and
// Algorithm 1 in the same order with the same numbers.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <charconv>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "cli_process.h"
#include "ctr/robot.h"
#include "ctr/sample_pipeline.h"
#include "estimator_worker.h"
#include "fake_device.h"
#include "test_robots.h"

using namespace ctr;
using ctr::pipeline::EstimatorWorker;
using ctr::pipeline::WorkerSettings;
using ctr::test::FakeDevice;

namespace {

constexpr int kSamples = 3000;
constexpr int kBatch = 100;

double parseExact(const QByteArray& text) {
    double v = std::numeric_limits<double>::quiet_NaN();
    std::from_chars(text.constData(), text.constData() + text.size(), v);
    return v;
}

std::string shortest(double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

}  // namespace

class TestPipelineConsumers : public QObject {
    Q_OBJECT
private slots:
    void workerAndCliAreBitIdentical();
};

void TestPipelineConsumers::workerAndCliAreBitIdentical() {
    Robot robot = test::paperTwoTubeRobot(true);
    robot.sensor.R_BS = Eigen::AngleAxisd(0.3, Vec3(0.2, -0.5, 1).normalized()).toRotationMatrix();
    robot.sensor.p_BS = Vec3(0.002, -0.001, -0.03);
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString robotPath = dir.filePath("robot.json");
    saveRobotFile(robot, robotPath.toStdString());

    Configuration q = Configuration::home(2);
    q.alpha[0] = 0.2;
    q.alpha[1] = 0.7;
    q.beta[0] = -0.02;
    q.beta[1] = -0.01;

    // The stream: a tip load that varies, sensor noise, spikes and dropped readings, in the
    // sensor frame (what a device delivers).
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(0.0, 0.003);
    std::vector<WrenchSample> samples(kSamples);
    std::string wrenchCsv = "t,fx,fy,fz,mx,my,mz\n";
    for (int k = 0; k < kSamples; ++k) {
        Wrench w_B;
        const double t = static_cast<double>(k) / 1000.0;
        w_B.force = Vec3(0.03 * std::sin(2 * M_PI * 2 * t) + noise(rng), noise(rng),
                         -0.12 + noise(rng));
        w_B.moment = Vec3(0.002 + 0.05 * noise(rng), 0.004 * std::cos(2 * M_PI * 3 * t), 0.0);
        // Raw sensor reading r with toBase(r) = w_B: f_S = R_BS^T f_B, m_S = R_BS^T (m_B - p x f_B).
        Wrench raw;
        raw.force = robot.sensor.R_BS.transpose() * w_B.force;
        raw.moment = robot.sensor.R_BS.transpose() * (w_B.moment - robot.sensor.p_BS.cross(w_B.force));
        if (k % 700 == 350) raw.force.y() += 20.0;  // spike
        if (k % 900 == 450) raw.moment.x() = std::numeric_limits<double>::quiet_NaN();
        samples[static_cast<std::size_t>(k)] = FakeDevice::sample(k, raw);
        wrenchCsv += shortest(t);
        for (int i = 0; i < 6; ++i) {
            wrenchCsv += ',';
            const double v = raw.toVec6()[i];
            if (std::isfinite(v)) wrenchCsv += shortest(v);  // NaN: an empty cell
        }
        wrenchCsv += '\n';
    }
    QFile wf(dir.filePath("w.csv")), cf(dir.filePath("c.csv"));
    QVERIFY(wf.open(QIODevice::WriteOnly) && cf.open(QIODevice::WriteOnly));
    wf.write(wrenchCsv.data(), static_cast<qint64>(wrenchCsv.size()));
    const std::string configCsv = "t,alpha_1,beta_1,alpha_2,beta_2\n0," + shortest(q.alpha[0]) +
                                  "," + shortest(q.beta[0]) + "," + shortest(q.alpha[1]) + "," +
                                  shortest(q.beta[1]) + "\n";
    cf.write(configCsv.data(), static_cast<qint64>(configCsv.size()));
    wf.close();
    cf.close();

    // Consumer 1: the estimator thread. The test pushes the samples itself (the fake device is
    // never started: this thread is the queue's one producer), a batch at a time, and reads
    // the snapshot of each batch's last sample.
    WorkerSettings settings;
    settings.maxBacklog = std::numeric_limits<int>::max();  // every sample estimated, in order
    EstimatorWorker worker(robot, settings);
    FakeDevice source;
    QVERIFY(worker.attach(&source));
    QVERIFY(worker.setConfiguration(q));
    QVERIFY(worker.start());
    struct Seen {
        std::int64_t sequence;
        EstimateStatus status;
        Vec3 tip;
        Mat3 R;
    };
    std::vector<Seen> seen;
    for (int first = 0; first < kSamples; first += kBatch) {
        for (int k = first; k < first + kBatch; ++k)
            QVERIFY(source.wrenches().tryPush(samples[static_cast<std::size_t>(k)]));
        const std::int64_t last = first + kBatch - 1;
        QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), worker.output().front().sequence == last),
                                 60000);
        const Snapshot& o = worker.output().front();
        Seen s{o.sequence, o.status, Vec3::Constant(std::nan("")), Mat3::Zero()};
        if (o.estimate.count > 0) {
            s.tip = o.estimate.p_B[o.estimate.count - 1];
            s.R = o.estimate.R_B[o.estimate.count - 1];
        }
        seen.push_back(s);
    }
    worker.stop();
    QCOMPARE(worker.output().front().samples, std::int64_t{kSamples});
    QCOMPARE(worker.output().front().skipped, std::int64_t{0});

    // Consumer 2: the CLI on the same stream, in the sensor frame, filter designed for 1 kHz.
    const QString tips = dir.filePath("tips.csv");
    const test::CliResult r = test::runCli(
        {"estimate", "--robot", robotPath, "--wrench-csv", dir.filePath("w.csv"), "--config-csv",
         dir.filePath("c.csv"), "--wrench-frame", "sensor", "--filter", "5,30", "--sample-rate",
         "1000", "--out", tips});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    QFile tf(tips);
    QVERIFY(tf.open(QIODevice::ReadOnly));
    const QList<QByteArray> lines = tf.readAll().split('\n');
    QCOMPARE(lines.size(), kSamples + 2);  // header, rows, the empty piece after the last LF

    int compared = 0, notOk = 0;
    for (const Seen& s : seen) {
        const QList<QByteArray> cells = lines[static_cast<int>(s.sequence) + 1].split(',');
        QCOMPARE(cells.size(), 14);
        QCOMPARE(QString(cells[13]), QString(statusWord(s.status)));
        if (s.status != EstimateStatus::Ok) {
            QVERIFY(cells[1].isEmpty());
            ++notOk;
            continue;
        }
        for (int i = 0; i < 3; ++i) QCOMPARE(parseExact(cells[1 + i]), s.tip[i]);  // bit for bit
        for (int i = 0; i < 9; ++i) QCOMPARE(parseExact(cells[4 + i]), s.R(i / 3, i % 3));
        ++compared;
    }
    // Every batch's last sample is compared; the spikes and NaN fall elsewhere: all ok.
    QCOMPARE(compared + notOk, kSamples / kBatch);
    QVERIFY(compared >= kSamples / kBatch - 2);
    // The counts agree too: both saw 4 spikes and 3 NaN (worker: failed, CLI: the summary).
    QCOMPARE(worker.output().front().failed, std::int64_t{7});
    QVERIFY2(r.out.startsWith("7 of 3000 samples not ok (3 non_finite, 4 outlier)"),
             r.out.constData());
}

QTEST_GUILESS_MAIN(TestPipelineConsumers)
#include "tst_pipeline_consumers.moc"
