// Fuzz target: robot descriptions (ctr::parseRobotJson, core/src/robot_json.cpp).
// Properties:
//  - the only exception that leaves parseRobotJson is ctr::RobotError (anything else escaping,
//    nlohmann's own exceptions included, is a bug: libFuzzer reports it as a crash);
//  - a RobotError's message is one short printable line (input quoted as an excerpt);
//  - a robot that parsed is written by robotToJson, and that text parses again to the same
//    robot, field by field and bit for bit, and writes the same text again.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "ctr/robot.h"
#include "fuzz_check.h"

namespace {

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <typename M>
bool sameMatrix(const M& a, const M& b) {
    for (Eigen::Index i = 0; i < a.size(); ++i) {
        if (!same(a.data()[i], b.data()[i])) return false;
    }
    return true;
}

bool sameRobot(const ctr::Robot& a, const ctr::Robot& b) {
    if (a.name != b.name || a.tubes.size() != b.tubes.size()) return false;
    for (std::size_t i = 0; i < a.tubes.size(); ++i) {
        const ctr::Tube& s = a.tubes[i];
        const ctr::Tube& t = b.tubes[i];
        if (s.name != t.name || !same(s.outerDiameter, t.outerDiameter) ||
            !same(s.innerDiameter, t.innerDiameter) || !same(s.straightLength, t.straightLength) ||
            !same(s.curvedLength, t.curvedLength) || !same(s.curvature, t.curvature) ||
            !same(s.youngsModulus, t.youngsModulus) || !same(s.poissonRatio, t.poissonRatio) ||
            !same(s.density, t.density))
            return false;
    }
    return sameMatrix(a.sensor.R_BS, b.sensor.R_BS) && sameMatrix(a.sensor.p_BS, b.sensor.p_BS) &&
           sameMatrix(a.sensor.tare_S.toVec6(), b.sensor.tare_S.toVec6()) &&
           sameMatrix(a.X_WB.p, b.X_WB.p) && sameMatrix(a.X_WB.R, b.X_WB.R) &&
           sameMatrix(a.gravity_W, b.gravity_W);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    ctr::Robot robot;
    try {
        robot = ctr::parseRobotJson(text, "fuzz.json");
    } catch (const ctr::RobotError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "RobotError message: %s", e.what());
        return 0;
    }

    const std::string json = ctr::robotToJson(robot);
    ctr::Robot again;
    try {
        again = ctr::parseRobotJson(json, "round-trip.json");
    } catch (const ctr::RobotError& e) {
        FUZZ_CHECK(false, "robotToJson wrote a file parseRobotJson refuses: %s\n%s", e.what(),
                   json.c_str());
    }
    FUZZ_CHECK(sameRobot(robot, again), "round trip changed the robot:\n%s", json.c_str());
    // Fields this target does not list by name (added later) are covered by the text.
    const std::string json2 = ctr::robotToJson(again);
    FUZZ_CHECK(json2 == json, "robotToJson is not a fixed point:\n%s\n---\n%s", json.c_str(),
               json2.c_str());
    return 0;
}
