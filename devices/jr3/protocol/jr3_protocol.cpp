#include "ctr/devices/jr3_protocol.h"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>

namespace ctr::devices {

// ---------------------------------------------------------------------------------------------
// ioctl numbers
//
// Checked against github.com/roboticslab-uc3m/jr3pci-linux (the driver's public source):
// - New = jr3pci-ioctl.h at 3edd5c1 (HEAD, unchanged since 8455cd0, 2017-05-30): per channel c,
//   RESET _IO(11c), FILTER0..6 _IOR(11c+1..11c+7, six_axis_array), ZEROOFFS _IO(11c+8),
//   GET_FULL_SCALES _IOR(11c+9, force_array), SET_FULL_SCALES _IOW(11c+10, force_array);
//   IOCTL_JR3_MAXNR 44. All 44 numbers read from that file match the formula below.
// - Old = jr3pci-ioctl.h at 288c16e (before 8455cd0): RESET _IO(10c), FILTERn _IOR(10c+1+n),
//   ZEROOFFS _IO(10c+8), GET_FULL_SCALES _IOR(10c+9); no SET_FULL_SCALES; MAXNR 40. The same
//   numbering is in roboticslab-uc3m/yarp-devices' copy (libraries/BodyYarp/Jr3/jr3pci-ioctl.h,
//   an older version of it). Two variants are not covered: the v0.3 release (8e36ba2) stops at
//   channel 1 (MAXNR 20; its numbers for channels 0-1 are the Old ones), and c6df68d adds
//   IOCTL3_JR3_SET_FULL_SCALES = _IOW(40) to Old (MAXNR 41) - refused here as in 288c16e.
// - The driver switches on the whole request (switch(cmd) in jr3pci-ioctl.c), so direction and
//   size must match too: the structs are both int-only (24 and 32 bytes).
// - A channel the board lacks answers -1 from the driver, i.e. EPERM in user space; any other
//   number is ENOTTY. FILTERn and GET_FULL_SCALES return copy_to_user's "bytes not copied",
//   so a positive return is a failure too.
namespace {

constexpr unsigned kJr3Magic = 'k';

/// The position of `request` in one channel's block.
int offsetInBlock(Jr3Request request, int filter) {
    switch (request) {
        case Jr3Request::Reset:
            return 0;
        case Jr3Request::Filter:
            return 1 + filter;
        case Jr3Request::ZeroOffsets:
            return 8;
        case Jr3Request::GetFullScales:
            return 9;
        case Jr3Request::SetFullScales:
            return 10;
    }
    return -1;
}

}  // namespace

std::string_view jr3IoctlVersionName(Jr3IoctlVersion version) {
    return version == Jr3IoctlVersion::Old ? "old" : "new";
}

std::string_view jr3RequestName(Jr3Request request) {
    switch (request) {
        case Jr3Request::Reset:
            return "RESET";
        case Jr3Request::Filter:
            return "FILTER";
        case Jr3Request::ZeroOffsets:
            return "ZEROOFFS";
        case Jr3Request::GetFullScales:
            return "GET_FULL_SCALES";
        case Jr3Request::SetFullScales:
            return "SET_FULL_SCALES";
    }
    return "?";
}

std::optional<unsigned long> jr3Ioctl(Jr3IoctlVersion version, int channel, Jr3Request request,
                                      int filter) {
    if (channel < 0 || channel >= kJr3Channels) return std::nullopt;
    if (request == Jr3Request::Filter) {
        if (filter < 0 || filter >= kJr3Filters) return std::nullopt;
    } else if (filter != 0) {
        return std::nullopt;
    }
    if (request == Jr3Request::SetFullScales && version == Jr3IoctlVersion::Old)
        return std::nullopt;
    const int stride = version == Jr3IoctlVersion::New ? 11 : 10;
    const auto nr = static_cast<unsigned>(stride * channel + offsetInBlock(request, filter));
    switch (request) {
        case Jr3Request::Reset:
        case Jr3Request::ZeroOffsets:
            return static_cast<unsigned long>(_IO(kJr3Magic, nr));
        case Jr3Request::Filter:
            return static_cast<unsigned long>(_IOR(kJr3Magic, nr, Jr3SixAxisArray));
        case Jr3Request::GetFullScales:
            return static_cast<unsigned long>(_IOR(kJr3Magic, nr, Jr3ForceArray));
        case Jr3Request::SetFullScales:
            return static_cast<unsigned long>(_IOW(kJr3Magic, nr, Jr3ForceArray));
    }
    return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// The real backend

namespace {

class PosixJr3Io final : public Jr3Io {
public:
    int open(const char* path) override { return ::open(path, O_RDWR | O_CLOEXEC); }
    int ioctl(int fd, unsigned long request, void* arg) override {
        return ::ioctl(fd, request, arg);
    }
    int close(int fd) override { return ::close(fd); }
};

}  // namespace

int Jr3Io::errorWord(int, int, std::uint16_t*) {
    errno = ENOTSUP;
    return -1;
}

Jr3Io& posixJr3Io() {
    static PosixJr3Io io;
    return io;
}

// ---------------------------------------------------------------------------------------------
// Scaling and checks

std::string_view jr3AxisName(int axis) {
    static constexpr std::array<std::string_view, 6> kNames{"fx", "fy", "fz", "mx", "my", "mz"};
    return axis >= 0 && axis < 6 ? kNames[static_cast<std::size_t>(axis)] : "?";
}

void checkJr3FullScales(const Jr3ForceArray& fullScales, std::string_view where) {
    for (int axis = 0; axis < 6; ++axis) {
        const int value = axis < 3 ? fullScales.f[axis] : fullScales.m[axis - 3];
        if (value > 0) continue;
        const char* unit = axis < 3 ? "N" : "dN·m";
        throw Jr3Error(std::string(where) + ": full scale of " + std::string(jr3AxisName(axis)) +
                       " is " + std::to_string(value) + " " + unit +
                       " (must be positive: no sensor, DSP not running, or a driver built "
                       "with another struct layout)");
    }
}

// ---------------------------------------------------------------------------------------------
// The error word

bool Jr3ErrorFlags::dataInvalid() const {
    for (bool s : saturated)
        if (s) return true;
    return watchDog || watchDog2 || calibrationCrcBad || systemBusy;
}

Jr3ErrorFlags decodeJr3Errors(std::uint16_t word) {
    Jr3ErrorFlags flags;
    for (std::size_t axis = 0; axis < 6; ++axis) flags.saturated[axis] = (word >> axis) & 1u;
    flags.memoryError = word & kJr3MemoryError;
    flags.sensorChange = word & kJr3SensorChange;
    flags.systemBusy = word & kJr3SystemBusy;
    flags.calibrationCrcBad = word & kJr3CalCrcBad;
    flags.watchDog2 = word & kJr3WatchDog2;
    flags.watchDog = word & kJr3WatchDog;
    flags.reservedBits = word & kJr3ReservedErrorBits;
    return flags;
}

std::string_view jr3ErrorBitName(Jr3ErrorBit bit) {
    switch (bit) {
        case kJr3FxSaturated:
            return "fx saturated";
        case kJr3FySaturated:
            return "fy saturated";
        case kJr3FzSaturated:
            return "fz saturated";
        case kJr3MxSaturated:
            return "mx saturated";
        case kJr3MySaturated:
            return "my saturated";
        case kJr3MzSaturated:
            return "mz saturated";
        case kJr3MemoryError:
            return "memory error";
        case kJr3SensorChange:
            return "sensor change";
        case kJr3SystemBusy:
            return "system busy";
        case kJr3CalCrcBad:
            return "calibration CRC bad";
        case kJr3WatchDog2:
            return "watchdog2";
        case kJr3WatchDog:
            return "watchdog";
    }
    return "reserved";
}

std::string describeJr3Errors(std::uint16_t word) {
    if (word == 0) return "no error";
    std::string text;
    for (unsigned b = 0; b < 16; ++b) {
        const auto bit = static_cast<std::uint16_t>(1u << b);
        if (!(word & bit)) continue;
        if (!text.empty()) text += ", ";
        text += jr3ErrorBitName(static_cast<Jr3ErrorBit>(bit));
        if (bit & kJr3ReservedErrorBits) text += " bit " + std::to_string(b);
    }
    return text;
}

// ---------------------------------------------------------------------------------------------
// Filters

double jr3FilterCutoffHz(int filter, double sampleRateHz) {
    if (filter < 0 || filter >= kJr3Filters)
        throw std::out_of_range("JR3 filter " + std::to_string(filter) + " is not 0..6");
    if (!(sampleRateHz > 0) || !std::isfinite(sampleRateHz))
        throw std::out_of_range("JR3 sample rate " + std::to_string(sampleRateHz) +
                                " Hz is not positive and finite");
    if (filter == 0) return std::numeric_limits<double>::infinity();
    // Filter 1 at rate/16, then each a quarter of the previous (JR3 DSP manual, "filter").
    return sampleRateHz / 16.0 / std::pow(4.0, filter - 1);
}

// ---------------------------------------------------------------------------------------------
// The reader

namespace {

// strerror_r is the GNU one (char*) under _GNU_SOURCE (g++'s default) and the POSIX one (int)
// otherwise: take either. strerror() itself is not thread-safe.
[[maybe_unused]] const char* errnoText(char* result, char*) {
    return result;
}
[[maybe_unused]] const char* errnoText(int, char* buffer) {
    return buffer;
}

const char* errnoDescription(int errorNumber, char* buffer, std::size_t size) {
    return errnoText(strerror_r(errorNumber, buffer, size), buffer);
}

}  // namespace

Jr3Reader::Jr3Reader(Jr3Io& io, Jr3ReaderConfig config) : m_io(io), m_config(std::move(config)) {
    const auto filter =
        jr3Ioctl(m_config.version, m_config.channel, Jr3Request::Filter, m_config.filter);
    const auto zero = jr3Ioctl(m_config.version, m_config.channel, Jr3Request::ZeroOffsets);
    const auto fullScale = jr3Ioctl(m_config.version, m_config.channel, Jr3Request::GetFullScales);
    if (m_config.channel < 0 || m_config.channel >= kJr3Channels)
        throw Jr3Error(m_config.path + ": JR3 channel " + std::to_string(m_config.channel) +
                       " is not 0..3");
    if (!filter)
        throw Jr3Error(m_config.path + ": JR3 filter " + std::to_string(m_config.filter) +
                       " is not 0..6");
    m_filterRequest = *filter;
    m_zeroRequest = *zero;
    m_fullScaleRequest = *fullScale;
}

Jr3Reader::~Jr3Reader() {
    close();
}

void Jr3Reader::open() {
    close();
    const std::string where =
        "channel " + std::to_string(m_config.channel) + " of " + m_config.path;
    const int fd = m_io.open(m_config.path.c_str());
    if (fd < 0) {
        const int e = errno;
        char buffer[128];
        throw Jr3Error("cannot open " + m_config.path + ": " +
                       errnoDescription(e, buffer, sizeof buffer) +
                       (e == ENOENT ? " (jr3pci module not loaded, or no /dev/jr3 node: "
                                      "mknod /dev/jr3 c 39 0)"
                                    : ""));
    }
    Jr3ForceArray fullScales{};
    const int rc = m_io.ioctl(fd, m_fullScaleRequest, &fullScales);
    if (rc != 0) {
        const int e = errno;
        m_io.close(fd);
        char buffer[128];
        throw Jr3Error("ioctl GET_FULL_SCALES (" +
                       std::string(jr3IoctlVersionName(m_config.version)) + " numbering) on " +
                       where + " failed: " +
                       (rc < 0 ? std::string(errnoDescription(e, buffer, sizeof buffer))
                               : "driver returned " + std::to_string(rc) + " bytes not copied") +
                       (rc < 0 && (e == ENOTTY || e == EPERM)
                            ? " (a channel the board lacks, or the other ioctl numbering)"
                            : ""));
    }
    try {
        checkJr3FullScales(fullScales, where);
    } catch (...) {
        m_io.close(fd);
        throw;
    }
    m_fullScales = fullScales;
    m_fd = fd;
}

void Jr3Reader::close() {
    if (m_fd < 0) return;
    m_io.close(m_fd);  // nothing to do about a failing close of a device
    m_fd = -1;
}

Jr3ReadResult Jr3Reader::fail(Jr3Call call, int errorNumber, int returned,
                              Jr3Request request) noexcept {
    Jr3ReadResult result;
    result.failedCall = call;
    result.errorNumber = errorNumber;
    char name[32];
    if (request == Jr3Request::Filter)
        std::snprintf(name, sizeof name, "FILTER%d", m_config.filter);
    else
        std::snprintf(name, sizeof name, "%.*s", int(jr3RequestName(request).size()),
                      jr3RequestName(request).data());
    if (call == Jr3Call::Open) {
        std::snprintf(m_message.data(), m_message.size(), "%s is not open (channel %d)",
                      m_config.path.c_str(), m_config.channel);
    } else if (returned < 0) {
        char buffer[128];
        std::snprintf(m_message.data(), m_message.size(),
                      "ioctl %s on channel %d of %s failed: %s (errno %d)", name, m_config.channel,
                      m_config.path.c_str(), errnoDescription(errorNumber, buffer, sizeof buffer),
                      errorNumber);
    } else {
        std::snprintf(m_message.data(), m_message.size(),
                      "ioctl %s on channel %d of %s failed: driver returned %d bytes not "
                      "copied",
                      name, m_config.channel, m_config.path.c_str(), returned);
    }
    result.message = m_message.data();
    return result;
}

Jr3ReadResult Jr3Reader::read() noexcept {
    if (m_fd < 0) return fail(Jr3Call::Open, EBADF, -1, Jr3Request::Filter);
    Jr3SixAxisArray counts{};
    const int rc = m_io.ioctl(m_fd, m_filterRequest, &counts);
    if (rc != 0) return fail(Jr3Call::Ioctl, rc < 0 ? errno : 0, rc, Jr3Request::Filter);

    Jr3ReadResult result;
    result.ok = true;
    for (int i = 0; i < 3; ++i) {
        result.sample.f_S[static_cast<std::size_t>(i)] = jr3Force(counts.f[i], m_fullScales.f[i]);
        result.sample.m_S[static_cast<std::size_t>(i)] = jr3Moment(counts.m[i], m_fullScales.m[i]);
        if (std::abs(jr3Counts(counts.f[i])) > kJr3FullScaleCounts)
            result.sample.beyondFullScale |= static_cast<std::uint16_t>(1u << i);
        if (std::abs(jr3Counts(counts.m[i])) > kJr3FullScaleCounts)
            result.sample.beyondFullScale |= static_cast<std::uint16_t>(1u << (i + 3));
    }
    if (m_errorWordSupported) {
        std::uint16_t word = 0;
        if (m_io.errorWord(m_fd, m_config.channel, &word) == 0) {
            result.sample.haveErrorWord = true;
            result.sample.errorWord = word;
        } else {
            // ENOTSUP/ENOTTY: the backend has no error word (the stock driver); anything else is
            // a failing board, which the next filter read reports.
            if (errno == ENOTSUP || errno == ENOTTY) m_errorWordSupported = false;
        }
    }
    if (m_config.leftHanded) {
        // The fix the driver's users apply to sensors reporting a left-handed frame
        // (DEVICES.md): x and mx negated.
        result.sample.f_S[0] = -result.sample.f_S[0];
        result.sample.m_S[0] = -result.sample.m_S[0];
    }
    return result;
}

Jr3ReadResult Jr3Reader::zeroOffsets() noexcept {
    if (m_fd < 0) return fail(Jr3Call::Open, EBADF, -1, Jr3Request::ZeroOffsets);
    const int rc = m_io.ioctl(m_fd, m_zeroRequest, nullptr);
    if (rc != 0) return fail(Jr3Call::Ioctl, rc < 0 ? errno : 0, rc, Jr3Request::ZeroOffsets);
    Jr3ReadResult result;
    result.ok = true;
    return result;
}

}  // namespace ctr::devices
