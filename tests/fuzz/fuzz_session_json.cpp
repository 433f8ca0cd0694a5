// Fuzz target: session.json's reader (core/src/session.cpp, ctr::session::parseSessionJson).
// Properties:
//  - the only exception that leaves it is SessionError, with a message of one short printable
//    line;
//  - a description that parsed writes (sessionToJson) a text that parses again to the same text
//    (the writer and the reader agree on every field);
//  - the same text as a fiducials file (parseFiducialsJson, whose entries session.json's
//    markers.fiducials shares) leaves only SessionError too.
#include <cstdint>
#include <string>

#include "ctr/session.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        (void)ctr::session::parseFiducialsJson(text, "fiducials.json");
    } catch (const ctr::session::SessionError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SessionError message: %s", e.what());
    }
    ctr::session::SessionInfo info;
    try {
        info = ctr::session::parseSessionJson(text, "fuzz.json");
    } catch (const ctr::session::SessionError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SessionError message: %s", e.what());
        return 0;
    }
    const std::string json = ctr::session::sessionToJson(info);
    std::string again;
    try {
        again = ctr::session::sessionToJson(ctr::session::parseSessionJson(json, "round-trip.json"));
    } catch (const ctr::session::SessionError& e) {
        FUZZ_CHECK(false, "sessionToJson wrote a text the reader refuses: %s\n%s", e.what(), json.c_str());
    }
    FUZZ_CHECK(again == json, "round trip changed the description:\n%s\n---\n%s", json.c_str(), again.c_str());
    return 0;
}
