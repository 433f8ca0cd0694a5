#include "ctr/configuration.h"
#include "ctr/segments.h"

#include <cmath>
#include <sstream>

namespace ctr {

Configuration Configuration::home(int tubes) {
    Configuration q;
    q.tubeCount = tubes;
    return q;
}

ConfigCheck checkConfiguration(const Robot& robot, const Configuration& q) noexcept {
    const int n = robot.tubeCount();
    if (q.tubeCount != n || n < 1 || n > kMaxTubes) return {ConfigIssue::WrongTubeCount, -1};
    for (int i = 0; i < n; ++i) {
        if (!std::isfinite(q.alpha[i]) || !std::isfinite(q.beta[i]))
            return {ConfigIssue::NonFinite, i};
    }
    for (int i = 0; i < n; ++i) {
        if (q.beta[i] > 0.0) return {ConfigIssue::BetaPositive, i};
    }
    for (int i = 0; i + 1 < n; ++i) {
        if (q.beta[i] > q.beta[i + 1]) return {ConfigIssue::BetaOrder, i};
        const double endInner = q.beta[i] + robot.tubes[i].length();
        const double endOuter = q.beta[i + 1] + robot.tubes[i + 1].length();
        // Equal ends are allowed; 1 nm absorbs rounding in beta + L (the segment merge tolerance).
        if (endInner < endOuter - kSegmentMergeTolerance) return {ConfigIssue::InnerTooShort, i};
    }
    if (q.beta[0] + robot.tubes[0].length() <= 0.0) return {ConfigIssue::NothingExtended, 0};
    return {};
}

std::string describe(const ConfigCheck& check, const Robot& robot, const Configuration& q) {
    if (check.ok()) return {};
    std::ostringstream out;
    out.precision(6);
    auto tubeName = [&](int i) {
        std::ostringstream t;
        t << "tube " << (i + 1);
        if (i >= 0 && i < robot.tubeCount() && !robot.tubes[i].name.empty())
            t << " (" << robot.tubes[i].name << ")";
        return t.str();
    };
    const int i = check.tube;
    switch (check.issue) {
        case ConfigIssue::Ok:
            break;
        case ConfigIssue::WrongTubeCount:
            out << "configuration has " << q.tubeCount << " tubes, the robot has "
                << robot.tubeCount();
            break;
        case ConfigIssue::NonFinite:
            out << tubeName(i) << ": alpha and beta must be finite numbers (alpha = " << q.alpha[i]
                << ", beta = " << q.beta[i] << ")";
            break;
        case ConfigIssue::BetaPositive:
            out << tubeName(i)
                << ": beta must be <= 0 (fully extended is 0), got beta = " << q.beta[i] * 1e3
                << " mm";
            break;
        case ConfigIssue::BetaOrder:
            out << tubeName(i) << ": beta_" << (i + 1) << " <= beta_" << (i + 2)
                << " is required (an inner tube cannot start in front of " << tubeName(i + 1)
                << "), got " << q.beta[i] * 1e3 << " mm > " << q.beta[i + 1] * 1e3 << " mm";
            break;
        case ConfigIssue::InnerTooShort:
            out << tubeName(i) << ": must reach at least as far as " << tubeName(i + 1) << " (beta_"
                << (i + 1) << " + L_" << (i + 1) << " >= beta_" << (i + 2) << " + L_" << (i + 2)
                << "), got " << (q.beta[i] + robot.tubes[i].length()) * 1e3 << " mm < "
                << (q.beta[i + 1] + robot.tubes[i + 1].length()) * 1e3 << " mm";
            break;
        case ConfigIssue::NothingExtended:
            out << tubeName(0) << ": is fully retracted (beta_1 + L_1 = "
                << (q.beta[0] + robot.tubes[0].length()) * 1e3
                << " mm <= 0): nothing lies in front of the base";
            break;
    }
    return out.str();
}

void validateConfiguration(const Robot& robot, const Configuration& q) {
    const ConfigCheck c = checkConfiguration(robot, q);
    if (!c.ok()) throw ConfigurationError(c, describe(c, robot, q));
}

}  // namespace ctr
