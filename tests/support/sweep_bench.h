#pragma once
// The sweep tests' rig (tst_sweep_runner, tst_sweep_dialog): the simulated sensor at 1 kHz
// (real time, no markers), the fake drive at 200 Hz and the estimator worker, wired by role.
// The drive's travel limits: every alpha within +-alphaLimit (its speed limit alphaSpeed), and
// with betaLimits every beta within [-0.1, 0] m.

#include <QJsonObject>
#include <QString>
#include <QStringList>

#include <memory>

#include "ctr/devices/fake_drive_device.h"
#include "ctr/devices/simulator_device.h"
#include "estimator_worker.h"
#include "test_robots.h"

namespace ctr::test {

struct SweepBenchOptions {
    /// Extra fake-drive settings, "key=value&key=value" (numbers as numbers).
    QString driveQuery;
    double alphaLimit = 3.0;
    double alphaSpeed = 3.0;
    bool betaLimits = true;
    double maxSpeedRadS = 3.0;  ///< the fake drive's speed
    /// The simulator's truth reaches the worker too.
    bool truth = true;
};

struct SweepBench {
    Robot robot = paperTwoTubeRobot();
    std::unique_ptr<devices::SimulatorDevice> sim;
    std::unique_ptr<devices::FakeDriveDevice> drive;
    std::unique_ptr<pipeline::EstimatorWorker> worker;
    QList<devices::DofLimits> limits;

    explicit SweepBench(const SweepBenchOptions& o = {}) {
        devices::SimulatorSettings s;
        s.sampleRateHz = 1000;
        s.markerRateHz = 0;
        s.pacing = devices::Pacing::Realtime;
        sim = std::make_unique<devices::SimulatorDevice>(robot, s);
        QJsonObject d;
        d.insert("rate_hz", 200);
        d.insert("max_speed_rad_s", o.maxSpeedRadS);
        for (const QString& kv : o.driveQuery.split('&', Qt::SkipEmptyParts)) {
            const QStringList p = kv.split('=');
            bool number = false;
            const double v = p.value(1).toDouble(&number);
            if (number)
                d.insert(p[0], v);
            else
                d.insert(p[0], p.value(1));
        }
        drive = std::make_unique<devices::FakeDriveDevice>(devices::FakeDriveSettings::fromJson(d));
        for (int t = 1; t <= 2; ++t) {
            limits.push_back({devices::Dof{devices::Dof::Kind::Alpha, t}, -o.alphaLimit, o.alphaLimit, o.alphaSpeed});
            if (o.betaLimits) limits.push_back({devices::Dof{devices::Dof::Kind::Beta, t}, -0.1, 0.0, 0.01});
        }
        drive->setRobot(robot);
        drive->setDriveLimits(limits);
        worker = std::make_unique<pipeline::EstimatorWorker>(robot, pipeline::WorkerSettings{});
        worker->attach(sim.get(), o.truth ? devices::Capability::Wrenches | devices::Capability::Truth
                                          : devices::Capabilities(devices::Capability::Wrenches));
        worker->attach(drive.get(), devices::Capability::Configurations);
    }
    SweepBench(const SweepBench&) = delete;
    SweepBench& operator=(const SweepBench&) = delete;
    ~SweepBench() {
        drive->stop();
        sim->stop();
        worker->stop();
    }
    bool start() { return worker->start() && sim->start() && drive->start(); }
};

}  // namespace ctr::test
