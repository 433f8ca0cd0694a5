#pragma once
/// The JR3 PCI force/torque sensor behind the `jr3pci-linux` character device, as plain C++20
/// and POSIX (no Qt): what the JR3 plugin does, tested without the kernel module (issue 10;
/// protocol facts: ../shared/spec/DEVICES.md, "JR3 PCI").
///
/// - jr3Ioctl(): the driver's ioctl request numbers for both of its header versions (one table,
///   computed with the real _IO/_IOR/_IOW macros on the driver's struct layouts).
/// - Jr3Io: the seam in front of open/ioctl/close; posixJr3Io() calls libc, tests inject a fake.
/// - jr3Force()/jr3Moment(): counts to N and N·m (full scale = ±16384 counts; moment full scales
///   in dN·m).
/// - decodeJr3Errors(): the DSP error word as named flags.
/// - jr3FilterCutoffHz(): the cut-off of each of the DSP's seven filters.
/// - Jr3Reader: opens the device, reads and checks the full scales (setup: throws), then reads
///   one scaled sample per read() (real-time: never throws, allocates nothing).
///
/// Frames: the sensor frame S as the DSP reports it; with `leftHanded` set, x and mx are negated
/// to make it right-handed (some sensors report a left-handed frame).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ctr::devices {

// ---------------------------------------------------------------------------------------------
// The driver's structs (jr3pci-ioctl.h). The user-space layout must match the module built: a
// branch of the driver uses double; this is the int one of the upstream header.

/// `six_axis_array`: what FILTER0..6 fill in; counts, sign-extended 16-bit DSP words.
struct Jr3SixAxisArray {
    int f[3];
    int m[3];
};
/// `force_array`: what GET_FULL_SCALES fills in (and SET_FULL_SCALES takes): fx, fy, fz in N,
/// mx, my, mz in dN·m for metric sensors, and the full scales of the two vectors v1, v2.
struct Jr3ForceArray {
    int f[3];
    int m[3];
    int v[2];
};
static_assert(sizeof(Jr3SixAxisArray) == 24 && sizeof(Jr3ForceArray) == 32,
              "the ioctl size field is computed from these: they must match the driver's");

// ---------------------------------------------------------------------------------------------
// ioctl numbers

/// The two numberings of jr3pci-ioctl.h in use; the user-space numbers must match the module
/// loaded (a mismatch reads the wrong channel or ENOTTY).
enum class Jr3IoctlVersion {
    /// jr3pci v0.3 and copies made before May 2017: 10 requests per channel (channel c starts at
    /// 10 c), no SET_FULL_SCALES, IOCTL_JR3_MAXNR 40.
    Old,
    /// jr3pci-linux since commit 8455cd0 (2017-05-30, "add IOCTLX_JR3_SET_FULL_SCALES ... update
    /// numbering (breaks bw compat)"): 11 per channel (channel c starts at 11 c), with
    /// SET_FULL_SCALES, IOCTL_JR3_MAXNR 44.
    New
};
/// "old" / "new".
std::string_view jr3IoctlVersionName(Jr3IoctlVersion version);

/// The requests of one channel, in the order of the header.
enum class Jr3Request {
    Reset,          ///< IOCTLc_JR3_RESET, _IO: resets the DSP
    Filter,         ///< IOCTLc_JR3_FILTERn, _IOR six_axis_array: filtered data, n = 0..6
    ZeroOffsets,    ///< IOCTLc_JR3_ZEROOFFS, _IO: the DSP's "reset offsets" (tare)
    GetFullScales,  ///< IOCTLc_JR3_GET_FULL_SCALES, _IOR force_array
    SetFullScales   ///< IOCTLc_JR3_SET_FULL_SCALES, _IOW force_array: New only (untested upstream)
};
/// "RESET", "FILTER", "ZEROOFFS", "GET_FULL_SCALES", "SET_FULL_SCALES" (the header's names).
std::string_view jr3RequestName(Jr3Request request);

inline constexpr int kJr3Channels = 4;  ///< channels 0..3 (boards have 1, 2 or 4)
inline constexpr int kJr3Filters = 7;   ///< filters 0..6

/// The ioctl request number of `request` on `channel` (0..3); `filter` (0..6) selects FILTERn
/// and must be 0 for the other requests. Empty (refused) for a channel or filter out of range,
/// and for SetFullScales in the Old numbering. Never throws.
std::optional<unsigned long> jr3Ioctl(Jr3IoctlVersion version, int channel, Jr3Request request,
                                      int filter = 0);

// ---------------------------------------------------------------------------------------------
// The seam

/// open/ioctl/close of the character device. Each returns what libc returns (-1 with errno set
/// on failure); a fake sets errno itself. The real backend is posixJr3Io().
struct Jr3Io {
    virtual ~Jr3Io() = default;
    /// open(path, O_RDWR | O_CLOEXEC).
    virtual int open(const char* path) = 0;
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
    virtual int close(int fd) = 0;
    /// The DSP error word of `channel` (watchdogs, calibration CRC, busy, per-axis saturation:
    /// Jr3ErrorBit) into `word`; 0 on success. The stock jr3pci-linux driver has no request that
    /// returns it, so the libc backend answers -1 with errno ENOTSUP and the reader stops asking;
    /// a backend with access to the board's DSP memory (or a fake) provides it.
    virtual int errorWord(int fd, int channel, std::uint16_t* word);
};
/// The backend calling libc's open(2), ioctl(2) and close(2) directly; stateless, shared.
Jr3Io& posixJr3Io();

// ---------------------------------------------------------------------------------------------
// Scaling

/// Counts at full scale: decoupled and filtered data are scaled so that ±16384 = full scale.
inline constexpr int kJr3FullScaleCounts = 16384;

/// The 16-bit DSP word in `raw` (its low 16 bits, sign-extended; the driver already sign-extends,
/// a build that does not gives 0x0000FFFF for -1: both read as -1).
constexpr int jr3Counts(int raw) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(raw & 0xFFFF));
}
/// Force in N from counts and the axis' full scale in N: counts * fullScaleN / 16384.
constexpr double jr3Force(int raw, int fullScaleN) {
    return double(jr3Counts(raw)) * double(fullScaleN) / kJr3FullScaleCounts;
}
/// Moment in N·m from counts and the axis' full scale in dN·m (metric sensors):
/// counts * fullScaleDNm / 16384 / 10.
constexpr double jr3Moment(int raw, int fullScaleDNm) {
    return double(jr3Counts(raw)) * double(fullScaleDNm) / kJr3FullScaleCounts / 10.0;
}

/// Axis names in the driver's order: "fx", "fy", "fz", "mx", "my", "mz"; index 0..5.
std::string_view jr3AxisName(int axis);

/// Thrown by checkJr3FullScales() and Jr3Reader::open().
class Jr3Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};
/// Checks the six full scales read from the DSP: each must be positive (0 or negative means no
/// sensor, a DSP not yet running or a wrong struct layout). Throws Jr3Error naming the first
/// bad axis, its value and `where` (e.g. "channel 0 of /dev/jr3").
void checkJr3FullScales(const Jr3ForceArray& fullScales, std::string_view where);

// ---------------------------------------------------------------------------------------------
// The DSP error word (JR3 DSP manual, "error_bits"; bit for bit as the Linux kernel's
// drivers/comedi/drivers/jr3_pci.h, enum error_bits_t). jr3pci-linux has no ioctl that returns
// it: the word is decoded here for a driver or board access that does.

enum Jr3ErrorBit : std::uint16_t {
    kJr3FxSaturated = 0x0001,
    kJr3FySaturated = 0x0002,
    kJr3FzSaturated = 0x0004,
    kJr3MxSaturated = 0x0008,
    kJr3MySaturated = 0x0010,
    kJr3MzSaturated = 0x0020,
    kJr3MemoryError = 0x0400,   ///< on-board RAM failed its power-up test
    kJr3SensorChange = 0x0800,  ///< another sensor passed its CRC check (latches)
    kJr3SystemBusy = 0x1000,    ///< DSP recomputing (~4 ms after a transform/full-scale change)
    kJr3CalCrcBad = 0x2000,     ///< calibration data incomplete or corrupt
    kJr3WatchDog2 = 0x4000,     ///< sensor data and clock not both received
    kJr3WatchDog = 0x8000       ///< sensor data line not acting correctly
};
/// Bits 6..9, reserved.
inline constexpr std::uint16_t kJr3ReservedErrorBits = 0x03C0;

/// The error word as flags; `saturated[axis]` in jr3AxisName() order.
struct Jr3ErrorFlags {
    std::array<bool, 6> saturated{};
    bool memoryError = false;
    bool sensorChange = false;
    bool systemBusy = false;
    bool calibrationCrcBad = false;
    bool watchDog2 = false;
    bool watchDog = false;
    std::uint16_t reservedBits = 0;  ///< set reserved bits, kept as they came
    /// True when the data cannot be trusted: a watchdog, bad calibration CRC, busy DSP or a
    /// saturated axis.
    bool dataInvalid() const;
    bool operator==(const Jr3ErrorFlags&) const = default;
};
Jr3ErrorFlags decodeJr3Errors(std::uint16_t word);
/// The name of one error bit ("fx saturated", "memory error", "sensor change", "system busy",
/// "calibration CRC bad", "watchdog2", "watchdog"); "reserved" for bits 6..9.
std::string_view jr3ErrorBitName(Jr3ErrorBit bit);
/// The names of the set bits, lowest bit first, joined by ", "; "no error" for 0. Allocates:
/// for messages, not the read path.
std::string describeJr3Errors(std::uint16_t word);

// ---------------------------------------------------------------------------------------------
// Filters

/// The DSP's usual sample rate.
inline constexpr double kJr3DefaultSampleRateHz = 8000.0;
/// The cut-off of filter `filter` (0..6) in Hz at the sensor's `sampleRateHz`: filter 0 is
/// decoupled and unfiltered (+infinity); filter 1 cuts at 1/16 of the rate and each following
/// one at a quarter of the one before (8 kHz: 500, 125, 31.25, 7.8125, 1.953, 0.4883 Hz).
/// Throws std::out_of_range for a filter outside 0..6 or a rate that is not positive and finite.
double jr3FilterCutoffHz(int filter, double sampleRateHz = kJr3DefaultSampleRateHz);

// ---------------------------------------------------------------------------------------------
// The reader

struct Jr3ReaderConfig {
    std::string path = "/dev/jr3";
    int channel = 0;  ///< 0..3
    int filter = 0;   ///< 0..6
    Jr3IoctlVersion version = Jr3IoctlVersion::New;
    bool leftHanded = false;  ///< negate x and mx (a sensor reporting a left-handed frame)
};

/// One scaled sample in the sensor frame S.
struct Jr3Sample {
    std::array<double, 3> f_S{};  ///< force, N
    std::array<double, 3> m_S{};  ///< moment, N·m
    /// Axes whose counts are beyond full scale (|counts| > 16384), as Jr3ErrorBit saturation
    /// bits (fx 0x01 .. mz 0x20): the reading is valid but out of the calibrated range.
    std::uint16_t beyondFullScale = 0;
    /// The DSP error word read with the sample (Jr3Io::errorWord), when the backend has it.
    bool haveErrorWord = false;
    std::uint16_t errorWord = 0;
};

/// The call that failed, for messages.
enum class Jr3Call { None, Open, Ioctl, Close };

/// What read() returns. On failure `message` names the call, the request, the path and the
/// errno text; it points into the reader and stays valid until its next read() or destruction.
struct Jr3ReadResult {
    bool ok = false;
    Jr3Sample sample;
    Jr3Call failedCall = Jr3Call::None;
    int errorNumber = 0;  ///< errno of the failed call; 0 when the driver returned a positive count
    const char* message = "";
};

/// Reads one channel of a JR3 board through a Jr3Io. Not thread-safe: one reader per thread.
class Jr3Reader {
public:
    /// Checks the configuration (channel 0..3, filter 0..6); opens nothing. Throws Jr3Error.
    Jr3Reader(Jr3Io& io, Jr3ReaderConfig config);
    ~Jr3Reader();  ///< closes the device if open
    Jr3Reader(const Jr3Reader&) = delete;
    Jr3Reader& operator=(const Jr3Reader&) = delete;

    /// Opens the device and reads the full scales (GET_FULL_SCALES), checked positive. Throws
    /// Jr3Error naming the path and the failed call with its errno text (setup, not real time).
    void open();
    bool isOpen() const { return m_fd >= 0; }
    void close();

    /// One sample of the configured filter, scaled with the full scales read by open(). Never
    /// throws, allocates nothing; a failed ioctl (e.g. EIO, ENODEV when the board goes away)
    /// is reported in the result and the device stays open (the caller closes and reopens).
    Jr3ReadResult read() noexcept;
    /// The DSP's "reset offsets" (ZEROOFFS) on this channel; same reporting as read().
    Jr3ReadResult zeroOffsets() noexcept;

    /// The full scales read by open(): fx, fy, fz in N, mx, my, mz in dN·m.
    const Jr3ForceArray& fullScales() const { return m_fullScales; }
    const Jr3ReaderConfig& config() const { return m_config; }
    /// Whether the backend answers Jr3Io::errorWord (known after the first read()).
    bool hasErrorWord() const { return m_errorWordSupported; }

private:
    Jr3ReadResult fail(Jr3Call call, int errorNumber, int returned, Jr3Request request) noexcept;

    Jr3Io& m_io;
    Jr3ReaderConfig m_config;
    unsigned long m_filterRequest = 0;
    unsigned long m_zeroRequest = 0;
    unsigned long m_fullScaleRequest = 0;
    int m_fd = -1;
    bool m_errorWordSupported = true;  // until the backend says ENOTSUP/ENOTTY
    Jr3ForceArray m_fullScales{};
    std::array<char, 256> m_message{};
};

}  // namespace ctr::devices
