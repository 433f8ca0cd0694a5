#pragma once
/// The GRBL drive's axis map: which GRBL axis moves which degree of freedom, and how GRBL's units
/// relate to SI. It is the value of the GRBL plugin's `map` setting
/// (`grbl:///dev/ttyUSB0?map=X:alpha_1,Y:alpha_2,Z:beta_2`); the parser lives here, plain C++
/// without Qt, so that the plugin's protocol library and the settings schema share it.
///
/// Text form: comma-separated items `AXIS:DOF[:SCALE[:OFFSET]]`, no white space:
/// - AXIS: X, Y or Z (stock GRBL 1.1), or A, B, C (6-axis GRBL forks); each at most once;
/// - DOF: alpha_i or beta_i, i = 1..6 (the configuration CSV's names, ctr/devices/dof.h; six,
///   because a GRBL controller has at most six axes); each at most once;
/// - SCALE: GRBL units per degree for an alpha (GRBL set up with degrees as its unit: steps/unit
///   = steps_per_rev * microsteps / 360), per millimetre for a beta; default 1; finite and not
///   zero (negative reverses the direction);
/// - OFFSET: the GRBL position (machine position, MPos, in GRBL units) at which the DOF is 0;
///   default 0; finite.
/// So grbl = OFFSET + SCALE * alpha[deg] or OFFSET + SCALE * beta[mm]; `X:alpha_1:2.5` puts
/// 90 deg at 225 GRBL units. Numbers are decimal (std::from_chars: no sign '+', no white space,
/// no trailing characters, no "nan" or "inf"). The default map is `X:alpha_1,Y:alpha_2` (the
/// paper's drive: two rotation steppers).

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ctr/devices/dof.h"
#include "ctr/devices/export.h"

namespace ctr::devices {

/// The highest tube number an axis map can name.
inline constexpr int kGrblMaxTube = 6;

/// One GRBL axis and the DOF it moves.
struct GrblAxis {
    char axis = 'X';     ///< 'X', 'Y', 'Z', 'A', 'B' or 'C'
    Dof dof;             ///< what it moves
    double scale = 1.0;  ///< GRBL units per degree (alpha) or per millimetre (beta); != 0
    double offset = 0;   ///< GRBL units at DOF = 0

    bool operator==(const GrblAxis&) const = default;
    /// GRBL units for `si` (rad for an alpha, m for a beta): offset + scale * si in deg or mm.
    CTR_DEVICES_EXPORT double toGrbl(double si) const;
    /// The DOF's value in SI (rad or m) at GRBL position `grbl`: (grbl - offset) / scale, then
    /// from degrees or millimetres.
    CTR_DEVICES_EXPORT double toSi(double grbl) const;
    /// A speed: GRBL units per minute (GRBL's feed rate F) for `siPerSecond` (rad/s or m/s).
    /// The offset plays no part; the sign of scale is dropped (a feed rate is positive).
    CTR_DEVICES_EXPORT double feedToGrbl(double siPerSecond) const;
};

class CTR_DEVICES_EXPORT GrblAxisMap {
public:
    /// A map text that breaks a rule. what() reads "map: <reason>"; the reason names the item
    /// (1-based) and quotes it as a short escaped excerpt (ctr::quoteExcerpt).
    class CTR_DEVICES_EXPORT Error : public std::invalid_argument {
    public:
        explicit Error(const std::string& reason);
        ~Error() override;
        const std::string& reason() const { return m_reason; }

    private:
        std::string m_reason;
    };

    /// The default map, X:alpha_1,Y:alpha_2.
    GrblAxisMap();
    /// A map built in code, held to parse()'s rules: throws Error for no axes, an unknown axis,
    /// a tube outside 1..kGrblMaxTube, a zero or non-finite scale, a non-finite offset, or a
    /// repeated axis or DOF.
    explicit GrblAxisMap(std::vector<GrblAxis> axes);

    /// Parses the text form (above). Throws Error for an empty text or item, an unknown axis or
    /// DOF, a repeated axis or DOF, a scale that is zero, not a number or not finite, an offset
    /// that is not a finite number, or more than four fields in an item.
    static GrblAxisMap parse(std::string_view text);
    /// The canonical text: items in the map's order, SCALE only when not 1 or when an OFFSET
    /// follows, OFFSET only when not 0, numbers in their shortest exact form (std::to_chars), so
    /// that parse(toString()) gives the same map bit for bit.
    std::string toString() const;

    const std::vector<GrblAxis>& axes() const { return m_axes; }
    /// The axis that moves `dof`, or null.
    const GrblAxis* find(const Dof& dof) const;
    /// The entry of GRBL axis `axis` ('X'...), or null.
    const GrblAxis* findAxis(char axis) const;

    bool operator==(const GrblAxisMap&) const = default;

private:
    std::vector<GrblAxis> m_axes;
};

}  // namespace ctr::devices
