// Fuzz target: rig files (ctr::devices::parseRig, devices/api/rig.cpp).
// Properties:
//  - the only exception that leaves parseRig is RigError (nlohmann's own exceptions, a
//    DeviceUriError of a device's URI, anything else escaping is a bug); its message is one
//    short printable line (text from the input quoted as an excerpt);
//  - a rig that parsed is written by rigToJson (which must not refuse it), and that text parses
//    again to the same rig, numbers bit for bit, and writes the same text again.
#include <cstdint>
#include <cstring>
#include <string>

#include "ctr/devices/rig.h"
#include "fuzz_check.h"

namespace {

using namespace ctr::devices;

bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

template <typename M>
bool sameMatrix(const M& a, const M& b) {
    for (Eigen::Index i = 0; i < a.size(); ++i)
        if (!sameBits(a.data()[i], b.data()[i])) return false;
    return true;
}

bool sameRig(const Rig& a, const Rig& b) {
    if (!(a == b)) return false;
    if (a.R_BS && !sameMatrix(*a.R_BS, *b.R_BS)) return false;
    if (a.p_BS && !sameMatrix(*a.p_BS, *b.p_BS)) return false;
    if (a.tare && !sameMatrix(a.tare->wrench_S.toVec6(), b.tare->wrench_S.toVec6())) return false;
    for (qsizetype i = 0; i < a.driveLimits.size(); ++i) {
        const DofLimits& x = a.driveLimits[i];
        const DofLimits& y = b.driveLimits[i];
        if (!sameBits(x.min, y.min) || !sameBits(x.max, y.max) || !sameBits(x.maxSpeed, y.maxSpeed))
            return false;
    }
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    Rig rig;
    try {
        rig = parseRig(text, "fuzz.json");
    } catch (const RigError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "RigError message: %s", e.what());
        return 0;
    }
    std::string json;
    try {
        json = rigToJson(rig);
    } catch (const RigError& e) {
        FUZZ_CHECK(false, "rigToJson refuses a rig parseRig accepted: %s", e.what());
    }
    Rig again;
    try {
        again = parseRig(json, "round-trip.json");
    } catch (const RigError& e) {
        FUZZ_CHECK(false, "rigToJson wrote a file parseRig refuses: %s\n%s", e.what(),
                   json.c_str());
    }
    FUZZ_CHECK(sameRig(rig, again), "round trip changed the rig:\n%s", json.c_str());
    const std::string json2 = rigToJson(again);
    FUZZ_CHECK(json2 == json, "rigToJson is not a fixed point:\n%s\n---\n%s", json.c_str(),
               json2.c_str());
    return 0;
}
