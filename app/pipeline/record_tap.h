#pragma once
/// The recording tap of the estimator thread: every sample the worker takes from the device
/// queues, copied as it was pushed into bounded lock-free queues that one recorder thread
/// drains at its own pace (a file writer; the lead's session recorder). The device queues have
/// one consumer, the worker (ctr::SpscQueue): a recorder cannot read them too, so the worker
/// hands each sample on here, beside estimating it.
///
/// What is recorded, per sample the worker takes (EstimatorWorker, estimator_worker.h):
///  - WrenchRecord: every wrench sample taken from the wrench source, bit for bit as the device
///    pushed it, including those the worker counts skipped (a backlog past maxBacklog: the
///    estimator may skip, the recording never does) and failed (the gate, the envelope);
///  - ConfigurationRecord: every configuration sample taken from any attached device (the
///    wrench source's own stream and each drive's), with the device's attach slot, before the
///    worker stamps or refuses it (a refused one is recorded and flagged);
///  - MarkerRecord: every marker frame taken, as the tracker pushed it (before the worker turns
///    garbage positions into dropped markers);
///  - EstimateRecord (RecordTapOptions::estimates): per sample estimated or failed (every
///    wrench sample not skipped) its time, status and Algorithm 1's tip pose in the base frame,
///    the row of `ctrsense-cli estimate`'s stream output (t,x,y,z,r11..r33,status); not the
///    whole backbone.
///
/// Guarantees:
///  - lossless while the recorder keeps up on average: a record is lost only when its queue is
///    full, and then it is counted (wrenchCounts() ...: `lost`), never waited for. The default
///    capacities (RecordTapOptions) hold 16 s of wrenches and estimates at 8 kHz, 8 s of
///    configurations at 8 kHz (the simulator's sweep pushes one per sample while the tubes
///    move; a GRBL drive reports at 5-10 Hz) and 11 s of marker frames at 360 Hz (4 s at
///    1 kHz): a recorder that stalls for 2 s (an fsync on a slow disk) fills at most a quarter
///    of any of them, so even the fsyncs of several streams stalling one after another lose
///    nothing, and a CSV writer formatting ~10^6 rows/s catches up within a fraction of a
///    second. Memory: 12.6 MB (wrenches, 96 B each) + 21 MB (configurations, 320 B) + 8.6 MB
///    (markers, 2.1 kB) + 16.8 MB (estimates, 128 B; only when asked), allocated and touched
///    (value-initialised) once, in the constructor, so that the worker takes no page fault on
///    them either;
///  - in order: each queue holds its records in the order the worker took the samples, which is
///    each device queue's order;
///  - the worker side (push*) allocates nothing, never blocks, never throws (noexcept; a
///    push is a copy into the ring and two relaxed counter stores);
///  - attachment (EstimatorWorker::setRecordTap): every sample taken from the moment the worker
///    adopts the tap (attachedNs()) until it releases it is recorded; setRecordTap(nullptr)
///    returns only once the worker has let go, and after that it never touches the tap again:
///    the recorder then drains what is left, and the queues and counts() are final. Swapping
///    one tap for another directly hands over between two samples: nothing is lost between them
///    and nothing is in both.
///
/// Threads: one producer, the estimator thread (push*, while attached); one consumer, the
/// recorder thread (the queues' tryPop, counts(), attachedNs()). Construct and destroy on any
/// thread while the tap is not attached. A tap is never shared by two workers.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "ctr/configuration.h"
#include "ctr/lockfree.h"
#include "ctr/samples.h"
#include "ctr/status.h"
#include "ctr/types.h"

namespace ctr::pipeline {

/// A wrench sample the worker took.
struct WrenchRecord {
    /// As the device pushed it, bit for bit (hostNs 0 if the device did not stamp it).
    WrenchSample sample;
    std::int64_t takenNs = 0;  ///< host steady clock (ctr::steadyNowNs()) when the worker took it
    /// Taken and counted skipped (the worker was more than maxBacklog behind): no estimate, no
    /// EstimateRecord. False for every sample estimated or failed.
    bool skipped = false;
    /// The host time the worker aligns a sample by: the device's stamp, else when it was taken.
    std::int64_t acquiredNs() const noexcept {
        return sample.hostNs != 0 ? sample.hostNs : takenNs;
    }
};

/// A configuration sample the worker took, from the wrench source's own stream (a simulator's
/// commanded configuration) or from another device's (a drive's actual configuration).
struct ConfigurationRecord {
    /// The device's attach slot: 0 for the first device given to EstimatorWorker::attach(),
    /// 1 for the second, ... (kept across stop() / start(); detachAll() forgets them).
    int device = 0;
    /// The estimate follows this stream. False: the wrench source's own stream while another
    /// device (a rig's drive) says where the tubes are; the worker drains it unused.
    bool used = true;
    /// Refused as garbage (wrong tube count, a non-finite value): the estimate kept the last
    /// good configuration (Snapshot::refusedSideSamples). Recorded all the same.
    bool refused = false;
    ConfigurationSample sample;  ///< as the device pushed it (hostNs 0 if unstamped)
    std::int64_t takenNs = 0;    ///< host steady clock when the worker took it
    /// The drive's commanded configuration (set-point) at this sample. Never filled by the
    /// worker (hasCommanded false): a drive reports its set-point through a getter
    /// (devices::DriveDevice::commandedConfiguration(), behind a mutex) and its signals
    /// (setpointAccepted), not in its sample stream, and the estimator thread takes no lock.
    /// The field is left for the recorder, which may fill it from the drive on its own thread,
    /// or for a drive that one day reports set-points in its samples.
    bool hasCommanded = false;
    Configuration commanded;
};

/// A marker frame the worker took.
struct MarkerRecord {
    int device = 0;            ///< the tracker's attach slot (as ConfigurationRecord::device)
    MarkerFrame frame;         ///< as the tracker pushed it (NaN for an occluded marker)
    std::int64_t takenNs = 0;  ///< host steady clock when the worker took it
};

/// One row of the estimate stream: a wrench sample the worker estimated or failed.
struct EstimateRecord {
    std::int64_t sequence = 0;  ///< the wrench sample's
    double t = 0;               ///< the wrench sample's time, s (the device's clock)
    std::int64_t hostNs = 0;    ///< the host time the sample is aligned by (acquiredNs())
    /// The sample's status (ctr/status.h): the gate's, else Algorithm 1's. Only Ok has a pose.
    EstimateStatus status = EstimateStatus::Ok;
    /// Algorithm 1's tip pose in the base frame B (m; rotation of the tip frame, z along the
    /// backbone): Snapshot::estimate.tip_B() of this sample, bit for bit. NaN unless ok.
    Vec3 p_B = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    Mat3 R_B = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
};

struct RecordTapOptions {
    /// Also record an EstimateRecord per sample (the estimate queue is allocated only then).
    bool estimates = false;
    // Capacities in records (SpscQueue rounds capacity + 1 up to a power of two: 2^k - 1 uses
    // its ring fully). See the header's comment for why these.
    std::size_t wrenchCapacity = (std::size_t{1} << 17) - 1;         ///< 16.4 s at 8 kHz, 96 B each
    std::size_t configurationCapacity = (std::size_t{1} << 16) - 1;  ///< 8.2 s at 8 kHz, 320 B
    std::size_t markerCapacity = (std::size_t{1} << 12) - 1;         ///< 11 s at 360 Hz, 2.1 kB
    std::size_t estimateCapacity = (std::size_t{1} << 17) - 1;       ///< 16.4 s at 8 kHz, 128 B
};

class RecordTap {
public:
    /// Allocates every queue (throws std::bad_alloc, std::length_error); capacities >= 1.
    explicit RecordTap(const RecordTapOptions& options = {});
    RecordTap(const RecordTap&) = delete;
    RecordTap& operator=(const RecordTap&) = delete;

    const RecordTapOptions& options() const noexcept { return m_options; }
    bool recordsEstimates() const noexcept { return m_options.estimates; }

    // --- consumer (the recorder thread) ---
    SpscQueue<WrenchRecord>& wrenches() noexcept { return m_wrenches; }
    SpscQueue<ConfigurationRecord>& configurations() noexcept { return m_configurations; }
    SpscQueue<MarkerRecord>& markers() noexcept { return m_markers; }
    /// Empty unless options().estimates.
    SpscQueue<EstimateRecord>& estimates() noexcept { return m_estimates; }

    /// Per stream: records the worker offered (pushed or lost) and those lost because the queue
    /// was full. What the recorder popped is offered - lost once the tap is detached (and, while
    /// attached, at most that). Any thread.
    struct Counts {
        std::int64_t offered = 0;
        std::int64_t lost = 0;
    };
    Counts wrenchCounts() const noexcept { return m_wrenchCounts.load(); }
    Counts configurationCounts() const noexcept { return m_configCounts.load(); }
    Counts markerCounts() const noexcept { return m_markerCounts.load(); }
    Counts estimateCounts() const noexcept { return m_estimateCounts.load(); }
    /// Every stream's lost records (what a recorder reports as "N rows lost").
    std::int64_t lost() const noexcept;

    /// Host steady clock when a worker first adopted this tap (0: not yet); the first records
    /// are samples taken at or after it. Any thread.
    std::int64_t attachedNs() const noexcept {
        return m_attachedNs.load(std::memory_order_acquire);
    }
    /// When the worker last let go of it (0: never, or attached again since). Any thread.
    std::int64_t releasedNs() const noexcept {
        return m_releasedNs.load(std::memory_order_acquire);
    }

    // --- producer (the estimator thread, while attached) ---
    void pushWrench(const WrenchSample& s, std::int64_t takenNs, bool skipped) noexcept;
    void pushConfiguration(int device, bool used, bool refused, const ConfigurationSample& c,
                           std::int64_t takenNs) noexcept;
    void pushMarkers(int device, const MarkerFrame& f, std::int64_t takenNs) noexcept;
    /// Pose ignored (NaN recorded) unless status is Ok. Does nothing unless options().estimates.
    void pushEstimate(std::int64_t sequence, double t, std::int64_t hostNs, EstimateStatus status,
                      const Pose& tip_B) noexcept;
    /// The worker adopted / released the tap (EstimatorWorker; the times above).
    void markAttached(std::int64_t nowNs) noexcept;
    void markReleased(std::int64_t nowNs) noexcept;

private:
    // One writer (the worker): plain load + store, no read-modify-write; readers see each
    // counter torn from the other at most by one record (two separate atomics).
    struct AtomicCounts {
        std::atomic<std::int64_t> offered{0}, lost{0};
        void add(bool stored) noexcept {
            offered.store(offered.load(std::memory_order_relaxed) + 1, std::memory_order_release);
            if (!stored)
                lost.store(lost.load(std::memory_order_relaxed) + 1, std::memory_order_release);
        }
        Counts load() const noexcept {
            // lost first: a record counted lost was counted offered before.
            Counts c;
            c.lost = lost.load(std::memory_order_acquire);
            c.offered = offered.load(std::memory_order_acquire);
            return c;
        }
    };

    RecordTapOptions m_options;
    SpscQueue<WrenchRecord> m_wrenches;
    SpscQueue<ConfigurationRecord> m_configurations;
    SpscQueue<MarkerRecord> m_markers;
    SpscQueue<EstimateRecord> m_estimates;
    // Scratch records the worker fills before a push (members, so that a 2 kB MarkerRecord is
    // not built on the worker's stack per frame). Worker only.
    ConfigurationRecord m_config;
    MarkerRecord m_marker;
    alignas(64) AtomicCounts m_wrenchCounts;
    AtomicCounts m_configCounts, m_markerCounts, m_estimateCounts;
    std::atomic<std::int64_t> m_attachedNs{0}, m_releasedNs{0};
};

}  // namespace ctr::pipeline
