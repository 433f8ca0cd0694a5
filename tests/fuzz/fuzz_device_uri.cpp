// Fuzz target: device URIs (ctr::devices::parseDeviceUri, devices/api/device_uri.cpp) against
// the simulator's real settings schema and the JR3, Net F/T and GRBL schemas of the tests
// (tests/devices/example_factories.h), and the GRBL axis map parser on the same bytes.
// Properties:
//  - the only exception that leaves parseDeviceUri is DeviceUriError (a SettingsError of the
//    schema is turned into one; anything else escaping is a bug); its message is one short
//    printable line and its part() is short ("query." and a key quoted as an excerpt of at most
//    40 bytes, each byte at most 4 characters: under 200);
//  - a URI that parses round-trips: deviceUri() of its settings does not throw, is printable
//    ASCII, parses back to the same settings (numbers bit for bit), and writing those again
//    gives the same text;
//  - GrblAxisMap::parse throws only GrblAxisMap::Error (a short line); a map that parses is
//    written by toString() and parses again to the same map, bit for bit, and the same text.
#include <QJsonObject>
#include <QString>

#include <cstdint>
#include <cstring>
#include <string>

#include "ctr/devices/device_uri.h"
#include "ctr/devices/grbl_axis_map.h"
#include "ctr/devices/simulator_device.h"
#include "example_factories.h"
#include "fuzz_check.h"

namespace {

using namespace ctr::devices;

struct Registry {
    SimulatorFactory sim;
    ctr::test::ExampleRegistry examples;
    DeviceRegistry registry;
    Registry() {
        registry.registerFactory(&sim);
        examples.registerAll(registry);
        FUZZ_CHECK(registry.factories().size() == 4, "registry of %lld",
                   static_cast<long long>(registry.factories().size()));
    }
};

const DeviceRegistry& registry() {
    static Registry r;
    return r.registry;
}

bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

bool sameSettings(const QJsonObject& a, const QJsonObject& b) {
    if (a != b) return false;
    for (auto it = a.begin(); it != a.end(); ++it)
        if (it.value().isDouble() && !sameBits(it.value().toDouble(), b.value(it.key()).toDouble()))
            return false;
    return true;
}

void checkUri(const QString& uri) {
    ResolvedDeviceUri r;
    try {
        r = parseDeviceUri(uri, registry());
    } catch (const DeviceUriError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "DeviceUriError message: %s", e.what());
        FUZZ_CHECK(e.part().size() < 200, "part: %s", e.part().c_str());
        return;
    }
    FUZZ_CHECK(r.factory != nullptr, "no factory");
    QString canonical;
    try {
        canonical = deviceUri(*r.factory, r.settings);
    } catch (const DeviceFactory::SettingsError& e) {
        FUZZ_CHECK(false, "deviceUri refuses parsed settings: %s", e.what());
    }
    for (const QChar c : canonical)
        FUZZ_CHECK(c.unicode() > 0x20 && c.unicode() < 0x7f, "canonical URI not printable: %s",
                   qPrintable(canonical));
    ResolvedDeviceUri again;
    try {
        again = parseDeviceUri(canonical, registry());
    } catch (const DeviceUriError& e) {
        FUZZ_CHECK(false, "the canonical URI does not parse: %s", e.what());
    }
    FUZZ_CHECK(again.factory == r.factory, "another factory for %s", qPrintable(canonical));
    FUZZ_CHECK(sameSettings(again.settings, r.settings), "round trip changed the settings: %s",
               qPrintable(canonical));
    const QString twice = deviceUri(*again.factory, again.settings);
    FUZZ_CHECK(twice == canonical, "not a fixed point:\n%s\n%s", qPrintable(canonical),
               qPrintable(twice));
}

void checkMap(const std::string& text) {
    GrblAxisMap map;
    try {
        map = GrblAxisMap::parse(text);
    } catch (const GrblAxisMap::Error& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 512), "map error message: %s", e.what());
        return;
    }
    const std::string written = map.toString();
    GrblAxisMap again;
    try {
        again = GrblAxisMap::parse(written);
    } catch (const GrblAxisMap::Error& e) {
        FUZZ_CHECK(false, "toString wrote a map parse refuses: %s: %s", written.c_str(), e.what());
    }
    FUZZ_CHECK(again.axes().size() == map.axes().size(), "%s", written.c_str());
    for (std::size_t i = 0; i < map.axes().size(); ++i) {
        const GrblAxis& a = map.axes()[i];
        const GrblAxis& b = again.axes()[i];
        FUZZ_CHECK(a.axis == b.axis && a.dof == b.dof && sameBits(a.scale, b.scale) &&
                       sameBits(a.offset, b.offset),
                   "round trip changed axis %zu: %s", i, written.c_str());
    }
    FUZZ_CHECK(again.toString() == written, "map text is not a fixed point: %s", written.c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    // Invalid UTF-8 becomes U+FFFD, as a command line read by Qt would.
    checkUri(QString::fromUtf8(bytes.data(), static_cast<qsizetype>(bytes.size())));
    checkMap(bytes);
    return 0;
}
