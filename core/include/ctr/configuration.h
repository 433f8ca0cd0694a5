#pragma once
/// Tube configuration (alpha_i, beta_i) and its validity rules (CONVENTIONS.md,
/// "Tubes and configuration"). Plain value, no heap: safe to copy on the real-time path.

#include <array>
#include <stdexcept>
#include <string>

#include "ctr/robot.h"

namespace ctr {

struct Configuration {
    int tubeCount = 0;
    std::array<double, kMaxTubes> alpha{};  ///< rad, rotation of tube i's base about +z of B
    std::array<double, kMaxTubes> beta{};   ///< m, translation, <= 0 (0 = fully extended)

    /// All tubes at alpha = 0, beta = 0 (fully extended).
    static Configuration home(int tubes);
};

/// Which validity rule a configuration breaks.
enum class ConfigIssue {
    Ok,
    WrongTubeCount,   ///< tubeCount differs from the robot's
    NonFinite,        ///< alpha or beta is NaN or infinite
    BetaPositive,     ///< beta_i > 0
    BetaOrder,        ///< beta_i > beta_{i+1} (an inner tube starts in front of its outer tube)
    InnerTooShort,    ///< beta_i + L_i < beta_{i+1} + L_{i+1}
    NothingExtended,  ///< beta_1 + L_1 <= 0: no tube in front of the base
};

struct ConfigCheck {
    ConfigIssue issue = ConfigIssue::Ok;
    int tube = -1;  ///< 0-based index of the offending tube, -1 if none
    bool ok() const { return issue == ConfigIssue::Ok; }
};

/// Checks the rules without allocating or throwing (real-time path).
ConfigCheck checkConfiguration(const Robot& robot, const Configuration& q) noexcept;

/// A message naming the tube (1-based number and name) and the violated rule; empty if ok.
std::string describe(const ConfigCheck& check, const Robot& robot, const Configuration& q);

class ConfigurationError : public std::runtime_error {
public:
    ConfigurationError(ConfigCheck check, const std::string& message)
        : std::runtime_error(message), m_check(check) {}
    ConfigCheck check() const { return m_check; }

private:
    ConfigCheck m_check;
};

/// Throws ConfigurationError with describe()'s message if the configuration is invalid.
void validateConfiguration(const Robot& robot, const Configuration& q);

}  // namespace ctr
