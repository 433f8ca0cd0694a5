#pragma once
/// The robot description: tubes, sensor calibration, base pose and gravity
/// (spec: shared/spec/robot.schema.md and CONVENTIONS.md "Tubes and configuration").
/// A Robot is validated once when it is made and then treated as immutable.

#include <stdexcept>
#include <string>
#include <vector>

#include "ctr/types.h"

namespace ctr {

/// One pre-curved tube: a straight part followed by a curved part of constant curvature.
struct Tube {
    std::string name;
    double outerDiameter = 0;   ///< m
    double innerDiameter = 0;   ///< m, 0 for a solid rod
    double straightLength = 0;  ///< m, from the tube's proximal end
    double curvedLength = 0;    ///< m, after the straight part
    double curvature = 0;       ///< 1/m, of the curved part
    double youngsModulus = 0;   ///< Pa
    double poissonRatio = 0;    ///< -
    double density = 0;         ///< kg/m^3

    double length() const { return straightLength + curvedLength; }
    /// Second moment of area I = pi (OD^4 - ID^4) / 64, m^4.
    double secondMoment() const;
    /// Polar moment J = 2 I, m^4.
    double polarMoment() const { return 2.0 * secondMoment(); }
    /// Cross-section area A = pi (OD^2 - ID^2) / 4, m^2.
    double area() const;
    /// Shear modulus G = E / (2 (1 + nu)), Pa.
    double shearModulus() const { return youngsModulus / (2.0 * (1.0 + poissonRatio)); }
    double bendingStiffness() const { return youngsModulus * secondMoment(); }   ///< E I, N·m^2
    double torsionalStiffness() const { return shearModulus() * polarMoment(); }  ///< G J, N·m^2
    double massPerLength() const { return density * area(); }                     ///< kg/m
};

/// Maps raw sensor readings (frame S) to the base-frame wrench (frame B, moment about B's origin).
struct SensorCalibration {
    Mat3 R_BS = Mat3::Identity();  ///< rotation_base_from_sensor
    Vec3 p_BS = Vec3::Zero();      ///< translation_base_from_sensor: S's origin in B, m
    Wrench tare_S;                 ///< bias subtracted from raw readings, sensor frame

    /// f_B = R_BS (f_S - tare_f), m_B = R_BS (m_S - tare_m) + p_BS x f_B.
    Wrench toBase(const Wrench& raw_S) const;
};

struct Robot {
    std::string name;
    std::vector<Tube> tubes;  ///< innermost (tube 1) first
    SensorCalibration sensor;
    Pose X_WB;                          ///< base pose: x_W = p + R x_B
    Vec3 gravity_W{0.0, 0.0, -9.81};    ///< m/s^2, world frame; zero turns gravity off

    int tubeCount() const { return static_cast<int>(tubes.size()); }
    /// Gravity expressed in the base frame, g_B = R_WB^T g_W.
    Vec3 gravity_B() const { return X_WB.R.transpose() * gravity_W; }
};

/// A robot file or description that breaks a rule of the schema. what() reads
/// "<file>: <field>: <reason>".
class RobotError : public std::runtime_error {
public:
    RobotError(std::string file, std::string field, std::string reason);
    const std::string& file() const { return m_file; }
    const std::string& field() const { return m_field; }
    const std::string& reason() const { return m_reason; }

private:
    std::string m_file, m_field, m_reason;
};

/// Checks every rule of robot.schema.md. `source` names the robot in messages (a file path).
/// Throws RobotError naming the first violated rule.
void validateRobot(const Robot& robot, const std::string& source = "robot");

/// Parses and validates a robot description. Unknown fields are errors.
/// Throws RobotError if the text is not valid JSON or breaks a rule.
Robot parseRobotJson(const std::string& text, const std::string& source = "robot");

/// Reads, parses and validates a robot file. Throws RobotError (unreadable file included).
Robot loadRobotFile(const std::string& path);

/// Writes the robot as JSON in the schema's format (SI units); parseRobotJson reads it back.
std::string robotToJson(const Robot& robot);

/// Writes robotToJson to a file. Throws RobotError if it cannot be written.
void saveRobotFile(const Robot& robot, const std::string& path);

}  // namespace ctr
