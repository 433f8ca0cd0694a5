#include "ctr/devices/grbl_axis_map.h"

#include <cmath>
#include <numbers>

#include "ctr/text.h"
#include "detail/number_text.h"

namespace ctr::devices {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kMmPerM = 1000.0;
constexpr std::string_view kAxes = "XYZABC";

/// The DOF's SI unit in GRBL's: degrees per radian or millimetres per metre.
double unitFactor(const Dof& dof) {
    return dof.isRotation() ? kDegPerRad : kMmPerM;
}

std::string itemText(std::size_t index, std::string_view item) {
    return "item " + std::to_string(index + 1) + " " + quoteExcerpt(item);
}

[[noreturn]] void fail(const std::string& reason) {
    throw GrblAxisMap::Error(reason);
}

std::string numberProblem(detail::NumberTextError e) {
    switch (e) {
        case detail::NumberTextError::Empty:
            return "is empty";
        case detail::NumberTextError::OutOfRange:
            return "is out of range";
        case detail::NumberTextError::NotFinite:
            return "is not finite";
        case detail::NumberTextError::NotANumber:
        case detail::NumberTextError::None:
            break;
    }
    return "is not a decimal number";
}

/// Checks one entry against the map's rules and the entries before it.
void checkAxis(const std::vector<GrblAxis>& before, const GrblAxis& a, const std::string& where) {
    if (kAxes.find(a.axis) == std::string_view::npos || a.axis == '\0')
        fail(where + ": unknown axis " + quoteExcerpt(std::string_view(&a.axis, 1)) +
             " (axes: X, Y, Z, A, B, C)");
    if (a.dof.tube < 1 || a.dof.tube > kGrblMaxTube)
        fail(where + ": tube " + std::to_string(a.dof.tube) + " is outside 1.." +
             std::to_string(kGrblMaxTube));
    if (!std::isfinite(a.scale) || a.scale == 0.0)
        fail(where + ": scale " + detail::formatReadable(a.scale) + " must be finite and not 0");
    if (!std::isfinite(a.offset))
        fail(where + ": offset " + detail::formatReadable(a.offset) + " must be finite");
    for (std::size_t i = 0; i < before.size(); ++i) {
        if (before[i].axis == a.axis)
            fail(where + ": duplicate axis " + std::string(1, a.axis) + " (item " +
                 std::to_string(i + 1) + " maps it)");
        if (before[i].dof == a.dof)
            fail(where + ": duplicate DOF " + a.dof.name() + " (item " + std::to_string(i + 1) +
                 " maps it)");
    }
}

}  // namespace

double GrblAxis::toGrbl(double si) const {
    return offset + scale * (si * unitFactor(dof));
}

double GrblAxis::toSi(double grbl) const {
    return (grbl - offset) / scale / unitFactor(dof);
}

double GrblAxis::feedToGrbl(double siPerSecond) const {
    return std::abs(scale) * siPerSecond * unitFactor(dof) * 60.0;
}

GrblAxisMap::Error::Error(const std::string& reason)
    : std::invalid_argument("map: " + reason), m_reason(reason) {}
GrblAxisMap::Error::~Error() = default;

GrblAxisMap::GrblAxisMap()
    : m_axes{GrblAxis{'X', Dof{Dof::Kind::Alpha, 1}}, GrblAxis{'Y', Dof{Dof::Kind::Alpha, 2}}} {}

GrblAxisMap::GrblAxisMap(std::vector<GrblAxis> axes) {
    if (axes.empty()) fail("no axis");
    for (std::size_t i = 0; i < axes.size(); ++i) {
        checkAxis(m_axes, axes[i], "axis " + std::to_string(i + 1));
        m_axes.push_back(axes[i]);
    }
}

GrblAxisMap GrblAxisMap::parse(std::string_view text) {
    if (text.empty()) fail("empty (give at least one AXIS:DOF, e.g. X:alpha_1)");
    GrblAxisMap map;
    map.m_axes.clear();
    std::size_t start = 0;
    for (std::size_t index = 0;; ++index) {
        const std::size_t comma = text.find(',', start);
        const std::string_view item = text.substr(
            start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
        const std::string where = itemText(index, item);
        // Items are checked as they come: six distinct axes at most, so a seventh item repeats
        // one and a 100 KB list is refused by its seventh item at the latest.
        if (item.empty()) fail(where + ": empty item (items are AXIS:DOF[:SCALE[:OFFSET]])");
        std::string_view fields[4];
        std::size_t count = 0;
        std::size_t from = 0;
        for (;;) {
            const std::size_t colon = item.find(':', from);
            if (count == 4) fail(where + ": more than 4 fields (AXIS:DOF[:SCALE[:OFFSET]])");
            fields[count++] = item.substr(
                from, colon == std::string_view::npos ? std::string_view::npos : colon - from);
            if (colon == std::string_view::npos) break;
            from = colon + 1;
        }
        if (count < 2) fail(where + ": no DOF (items are AXIS:DOF[:SCALE[:OFFSET]])");
        GrblAxis axis;
        if (fields[0].size() != 1 || kAxes.find(fields[0][0]) == std::string_view::npos)
            fail(where + ": unknown axis " + quoteExcerpt(fields[0]) + " (axes: X, Y, Z, A, B, C)");
        axis.axis = fields[0][0];
        const std::optional<Dof> dof = parseDof(fields[1], kGrblMaxTube);
        if (!dof)
            fail(where + ": unknown DOF " + quoteExcerpt(fields[1]) + " (alpha_1..alpha_" +
                 std::to_string(kGrblMaxTube) + ", beta_1..beta_" + std::to_string(kGrblMaxTube) +
                 ")");
        axis.dof = *dof;
        if (count >= 3) {
            const auto e = detail::parseDouble(fields[2], axis.scale);
            if (e == detail::NumberTextError::NotFinite)
                fail(where + ": scale " + quoteExcerpt(fields[2]) + " must be finite and not 0");
            if (e != detail::NumberTextError::None)
                fail(where + ": scale " + quoteExcerpt(fields[2]) + " " + numberProblem(e));
        }
        if (count == 4) {
            const auto e = detail::parseDouble(fields[3], axis.offset);
            if (e != detail::NumberTextError::None)
                fail(where + ": offset " + quoteExcerpt(fields[3]) + " " + numberProblem(e));
        }
        checkAxis(map.m_axes, axis, where);
        map.m_axes.push_back(axis);
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return map;
}

std::string GrblAxisMap::toString() const {
    std::string text;
    for (const GrblAxis& a : m_axes) {
        if (!text.empty()) text += ',';
        text += a.axis;
        text += ':';
        text += a.dof.name();
        // An offset of -0.0 is written too (parse(toString()) is exact bit for bit); a scale
        // of -0.0 cannot occur (zero is refused).
        const bool writeOffset = a.offset != 0.0 || std::signbit(a.offset);
        if (a.scale != 1.0 || writeOffset) text += ':' + detail::formatDouble(a.scale);
        if (writeOffset) text += ':' + detail::formatDouble(a.offset);
    }
    return text;
}

const GrblAxis* GrblAxisMap::find(const Dof& dof) const {
    for (const GrblAxis& a : m_axes)
        if (a.dof == dof) return &a;
    return nullptr;
}

const GrblAxis* GrblAxisMap::findAxis(char axis) const {
    for (const GrblAxis& a : m_axes)
        if (a.axis == axis) return &a;
    return nullptr;
}

}  // namespace ctr::devices
