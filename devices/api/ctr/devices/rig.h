#pragma once
/// A rig: the robot file and the devices that run together (docs/rig-format.md), with the
/// sensor's mounting calibration, its last tare and the drive's limits, so that a rig reopens
/// as it was left. JSON, read as strictly as a robot file (core/src/robot_json.cpp): unknown
/// fields, repeated fields, wrong types and values out of range are errors naming the file, the
/// field's path and the reason.
///
///     {
///       "name": "bench",
///       "robot": "../robots/robot-paper-two-tube.json",
///       "devices": [
///         {"name": "sensor", "uri": "jr3:///dev/jr3?rate_hz=8000", "roles": ["wrench"]},
///         {"name": "drive", "uri": "grbl:///dev/ttyUSB0", "roles": ["drive"]}
///       ],
///       "sensor": {"rotation_base_from_sensor": [[1,0,0],[0,1,0],[0,0,1]],
///                  "translation_base_from_sensor": [0, 0, 0.012]},
///       "tare": {"wrench_s": [0.1, 0, -0.2, 0, 0, 0], "taken_at": "2025-03-14T09:26:53Z"},
///       "drive_limits": {"alpha_1": {"min_rad": -6.3, "max_rad": 6.3, "max_speed_rad_s": 3.1},
///                        "beta_1": {"min_m": -0.1, "max_m": 0, "max_speed_m_s": 0.01}}
///     }
///
/// Reading a rig checks each device URI's syntax (splitDeviceUri) but asks no plugin: a rig
/// names devices whose plugins may be missing on this machine; parseDeviceUri() with the
/// registry resolves them when the rig is opened.

#include <QList>
#include <QString>

#include <optional>
#include <stdexcept>
#include <string>

#include "ctr/devices/dof.h"
#include "ctr/devices/export.h"
#include "ctr/robot.h"
#include "ctr/types.h"

namespace ctr::devices {

/// What a device does in the rig.
enum class RigRole {
    Wrench,   ///< the F/T sensor whose samples are estimated (exactly one per rig)
    Drive,    ///< sets and reports the configuration (at most one)
    Tracker,  ///< marker positions (any number)
};

/// "wrench", "drive", "tracker" (the file's names).
CTR_DEVICES_EXPORT const char* toString(RigRole role);
/// The role named `name`, or empty.
CTR_DEVICES_EXPORT std::optional<RigRole> parseRigRole(const QString& name);

struct CTR_DEVICES_EXPORT RigDevice {
    QString name;          ///< unique in the rig; 1..64 characters, no control characters
    QString uri;           ///< device URI (ctr/devices/device_uri.h)
    QList<RigRole> roles;  ///< at least one, each once, in the file's order

    bool hasRole(RigRole role) const { return roles.contains(role); }
    bool operator==(const RigDevice&) const = default;
};

/// One DOF's travel and speed limits for the drive: alpha in rad and rad/s, beta in m and m/s
/// (cable wind-up, tubes that snap when rotated too far or too fast).
struct CTR_DEVICES_EXPORT DofLimits {
    Dof dof;
    double min = 0;       ///< rad or m; min <= max
    double max = 0;       ///< rad or m; a beta's max <= 0 (beta <= 0, CONVENTIONS.md)
    double maxSpeed = 0;  ///< rad/s or m/s; > 0

    bool operator==(const DofLimits&) const = default;
};

/// The last tare: the raw reading subtracted as bias, and when it was taken.
struct CTR_DEVICES_EXPORT RigTare {
    Wrench wrench_S;  ///< sensor frame, N and N·m
    QString takenAt;  ///< ISO-8601 UTC: "2025-03-14T09:26:53Z", optionally ".123" before the Z

    bool operator==(const RigTare& o) const {
        return wrench_S.force == o.wrench_S.force && wrench_S.moment == o.wrench_S.moment &&
               takenAt == o.takenAt;
    }
};

/// Bounds a rig's numbers are checked against (besides signs and order), SI units.
struct RigLimits {
    static constexpr int kMaxDevices = 64;
    static constexpr int kMaxNameChars = 64;      ///< a device's name
    static constexpr int kMaxRigNameChars = 200;  ///< the rig's name
    static constexpr int kMaxPathBytes = 4096;    ///< the robot path (PATH_MAX)
    static constexpr int kMaxUriBytes = 65536;    ///< a device URI
    /// |alpha limits| <= 1000 rad (160 turns: past any cable's wind-up), speed <= 1000 rad/s.
    static constexpr double kMaxAngle = 1000.0;
    static constexpr double kMaxAngularSpeed = 1000.0;
    /// beta limits within -5 m..0 (PlausibleRange::kMaxLength: no tube is longer), speed <= 10 m/s.
    static constexpr double kMaxTranslation = PlausibleRange::kMaxLength;
    static constexpr double kMaxLinearSpeed = 10.0;
};

struct CTR_DEVICES_EXPORT Rig {
    QString name;  ///< 1..200 characters, no control characters
    /// The robot file as written: relative to the rig file's folder, or absolute. Empty: the
    /// rig names none (the application keeps its current robot).
    QString robot;
    QList<RigDevice> devices;  ///< in the file's order
    /// The sensor's mounting calibration (robot.schema.md's sensor section: R_BS maps sensor
    /// axes into the base frame, p_BS is the sensor origin in B). Each, when present, overrides
    /// the robot file's.
    std::optional<Mat3> R_BS;     ///< sensor.rotation_base_from_sensor
    std::optional<Vec3> p_BS;     ///< sensor.translation_base_from_sensor, m
    std::optional<RigTare> tare;  ///< overrides the robot file's sensor.tare
    /// Drive limits, each DOF at most once, in the configuration CSV's order (alpha_1, beta_1,
    /// alpha_2, ...; setDriveLimits() keeps it).
    QList<DofLimits> driveLimits;

    /// Today's default: one device "sim" (`sim://`) holding every role, no robot file, no
    /// calibration, tare or limits.
    static Rig defaultRig();

    /// The devices holding `role`, in order.
    QList<const RigDevice*> devicesWithRole(RigRole role) const;
    /// The first device holding `role`, or null.
    const RigDevice* deviceWithRole(RigRole role) const;
    /// The limits of `dof`, or null.
    const DofLimits* limitsOf(const Dof& dof) const;
    /// Adds or replaces the limits of limits.dof, keeping driveLimits in CSV order.
    void setDriveLimits(const DofLimits& limits);
    /// The robot file's path for a rig read from `rigFile`: robot as is if absolute, else
    /// relative to rigFile's folder, cleaned (QDir::cleanPath). Empty if robot is.
    QString robotPath(const QString& rigFile) const;

    bool operator==(const Rig& o) const;
};

/// A rig file or rig that breaks a rule. what() reads "<file>: <field>: <reason>" (without
/// "<field>: " when the whole file is concerned); values quoted from the file are short escaped
/// excerpts (ctr::quoteExcerpt).
class CTR_DEVICES_EXPORT RigError : public std::runtime_error {
public:
    RigError(std::string file, std::string field, std::string reason);
    ~RigError() override;
    const std::string& file() const { return m_file; }
    /// The path to the field: "devices[1].roles[0]", "drive_limits.alpha_1.max_rad", "" for the
    /// whole file.
    const std::string& field() const { return m_field; }
    const std::string& reason() const { return m_reason; }

private:
    std::string m_file, m_field, m_reason;
};

/// Checks every rule of docs/rig-format.md on a rig (read or built in code): names, URIs'
/// syntax, roles (exactly one wrench source, at most one drive), the calibration (R_BS a
/// rotation within 1e-6, |p_BS| <= 10 m), the tare (finite, |f| <= 1e5 N, |m| <= 1e4 N·m, the
/// time ISO-8601 UTC) and the limits (RigLimits, min <= max, the CSV order). `source` names the
/// rig in messages. Throws RigError naming the first field that breaks a rule.
CTR_DEVICES_EXPORT void validateRig(const Rig& rig, const std::string& source = "rig");

/// Parses and validates a rig file's text (UTF-8 JSON). Unknown and repeated fields are errors,
/// and so is anything but white space after the document (a NUL byte included) and nesting
/// deeper than 64 levels. Throws RigError ("invalid JSON: ..." for a syntax error).
CTR_DEVICES_EXPORT Rig parseRig(const std::string& text, const std::string& source = "rig");

/// Reads (ctr::readInputFile: a regular file of at most 16 MiB, checked before reading) and
/// parses a rig file. Throws RigError(path, "", reason) for a file that cannot be used, else as
/// parseRig.
CTR_DEVICES_EXPORT Rig loadRigFile(const QString& path);

/// The rig as the file format's JSON text (2-space indented, fields in the format's order,
/// numbers in their shortest exact form): parseRig reads it back to an equal rig, and writing
/// that again gives the same text. Throws RigError if validateRig refuses the rig.
CTR_DEVICES_EXPORT std::string rigToJson(const Rig& rig);

/// Writes rigToJson to `path` atomically (QSaveFile: a failed write leaves the old file).
/// Throws RigError if the rig is invalid or the file cannot be written.
CTR_DEVICES_EXPORT void saveRigFile(const Rig& rig, const QString& path);

/// `robot` with the rig's calibration and tare in place of the robot file's (those the rig
/// has), validated again. Throws RobotError (validateRobot's) for a result it refuses.
CTR_DEVICES_EXPORT Robot applyRigCalibration(const Robot& robot, const Rig& rig);

}  // namespace ctr::devices
