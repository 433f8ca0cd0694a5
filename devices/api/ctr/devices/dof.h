#pragma once
/// One degree of freedom of a configuration, named as the configuration CSV names its columns
/// (CONVENTIONS.md "Files"): "alpha_i" is the rotation of tube i's base (rad), "beta_i" its
/// translation (m), tube 1 the innermost. Drive mappings (the GRBL axis map) and the rig file's
/// drive limits key their entries by these names. Plain C++ (no Qt): protocol libraries use it.

#include <optional>
#include <string>
#include <string_view>

#include "ctr/devices/export.h"
#include "ctr/types.h"

namespace ctr::devices {

struct Dof {
    enum class Kind { Alpha, Beta };
    Kind kind = Kind::Alpha;
    int tube = 1;  ///< 1 (innermost) .. kMaxTubes

    bool operator==(const Dof&) const = default;
    bool isRotation() const { return kind == Kind::Alpha; }
    /// "alpha_<tube>" or "beta_<tube>".
    CTR_DEVICES_EXPORT std::string name() const;
    /// Position in the configuration CSV's column order (alpha_1, beta_1, alpha_2, ...): 0-based.
    int order() const { return 2 * (tube - 1) + (kind == Kind::Beta ? 1 : 0); }
};

/// Parses "alpha_<i>" / "beta_<i>" with i a decimal number 1..maxTube, no sign, no leading zero,
/// nothing around it. Empty if `name` is anything else.
CTR_DEVICES_EXPORT std::optional<Dof> parseDof(std::string_view name, int maxTube = kMaxTubes);

}  // namespace ctr::devices
