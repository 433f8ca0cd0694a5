#pragma once
// A scripted wrench source for the worker tests: its thread pushes `script` in order (waiting
// whenever the queue is full, so nothing is lost), then, if `endless`, keeps pushing
// `endlessRaw_S` with the following sequence numbers, 10 samples per millisecond of wall time.
// The test may push into the queues itself before start() (the handover through the thread's
// start orders it) and into configurations() / markers() at any time: each queue keeps a single
// producer as long as the device thread only pushes wrenches.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <vector>

#include "ctr/devices/device.h"
#include "ctr/snapshot.h"

namespace ctr::test {

class FakeDevice : public devices::Device {
public:
    explicit FakeDevice(devices::Capabilities caps = devices::Capability::Wrenches,
                        std::size_t wrenchCapacity = 4096)
        : Device(caps, makeCapacities(wrenchCapacity)) {}
    ~FakeDevice() override { stop(); }

    QString kind() const override { return QStringLiteral("fake"); }
    double nominalSampleRateHz() const override { return 1000.0; }
    bool latestTruth(Backbone& out) override {
        if (truth.count == 0) return false;
        copyBackbone(truth, out);  // set up before start(), read-only afterwards
        return true;
    }

    std::vector<WrenchSample> script;  // set before start()
    bool endless = false;
    Wrench endlessRaw_S;
    std::int64_t nextSequence = 0;  // endless: first sequence number after the script
    Backbone truth;                 // for Capability::Truth
    std::atomic<std::int64_t> pushed{0};

    static WrenchSample sample(std::int64_t k, const Wrench& raw_S) {
        WrenchSample s;
        s.sequence = k;
        s.t = static_cast<double>(k) / 1000.0;
        s.raw_S = raw_S;
        return s;
    }

protected:
    void run() override {
        for (const WrenchSample& s : script) {
            while (!wrenches().tryPush(s))
                if (!sleepUnlessStopped(std::chrono::microseconds(20))) return;
            pushed.fetch_add(1, std::memory_order_relaxed);
        }
        std::int64_t k = nextSequence;
        while (endless && !stopRequested()) {
            for (int i = 0; i < 10; ++i) {
                if (wrenches().tryPush(sample(k, endlessRaw_S))) {
                    ++k;
                    pushed.fetch_add(1, std::memory_order_relaxed);
                }
            }
            sleepUnlessStopped(std::chrono::milliseconds(1));
        }
    }

private:
    static devices::QueueCapacities makeCapacities(std::size_t wrenches) {
        devices::QueueCapacities c;
        c.wrenches = wrenches;
        return c;
    }
};

}  // namespace ctr::test
