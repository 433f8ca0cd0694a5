#pragma once
// Robots built in code for the core tests (no file reading, so they do not depend on robot_json).

#include "ctr/robot.h"

namespace ctr::test {

/// The paper's Table 1 inner rod: nylon, 2.8 mm solid, 178.8 mm straight + 150 mm at 10.47 1/m.
inline Tube paperInnerRod() {
    Tube t;
    t.name = "inner rod";
    t.outerDiameter = 0.0028;
    t.innerDiameter = 0.0;
    t.straightLength = 0.1788;
    t.curvedLength = 0.150;
    t.curvature = 10.47;
    t.youngsModulus = 1.7e9;
    t.poissonRatio = 0.35;
    t.density = 1140;
    return t;
}

/// The paper's Table 1 outer tube (100 mm curved variant).
inline Tube paperOuterTube() {
    Tube t = paperInnerRod();
    t.name = "outer tube";
    t.outerDiameter = 0.0051;
    t.innerDiameter = 0.0034;
    t.straightLength = 0.1093;
    t.curvedLength = 0.100;
    t.curvature = 6.98;
    return t;
}

inline Robot singleTubeRobot(const Tube& t, bool gravity = false) {
    Robot r;
    r.name = "single tube";
    r.tubes = {t};
    if (!gravity) r.gravity_W.setZero();
    return r;
}

inline Robot paperTwoTubeRobot(bool gravity = true) {
    Robot r;
    r.name = "paper two-tube";
    r.tubes = {paperInnerRod(), paperOuterTube()};
    if (!gravity) r.gravity_W.setZero();
    return r;
}

/// The three-tube NiTi example of shared/spec (robot-nitinol-three-tube.json).
inline Robot nitinolThreeTubeRobot() {
    auto tube = [](const char* name, double od, double id, double ls, double lc, double k) {
        Tube t;
        t.name = name;
        t.outerDiameter = od;
        t.innerDiameter = id;
        t.straightLength = ls;
        t.curvedLength = lc;
        t.curvature = k;
        t.youngsModulus = 58e9;
        t.poissonRatio = 0.33;
        t.density = 6450;
        return t;
    };
    Robot r;
    r.name = "three-tube NiTi";
    r.tubes = {tube("inner", 0.00092, 0.00080, 0.300, 0.050, 14.0),
               tube("middle", 0.00160, 0.00127, 0.200, 0.070, 8.0),
               tube("outer", 0.00240, 0.00200, 0.130, 0.060, 4.0)};
    return r;
}

}  // namespace ctr::test
