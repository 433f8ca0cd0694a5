#include "ctr/devices/dof.h"

#include <charconv>

namespace ctr::devices {

std::string Dof::name() const {
    return (kind == Kind::Alpha ? "alpha_" : "beta_") + std::to_string(tube);
}

std::optional<Dof> parseDof(std::string_view name, int maxTube) {
    Dof dof;
    std::string_view number;
    if (name.substr(0, 6) == "alpha_") {
        dof.kind = Dof::Kind::Alpha;
        number = name.substr(6);
    } else if (name.substr(0, 5) == "beta_") {
        dof.kind = Dof::Kind::Beta;
        number = name.substr(5);
    } else {
        return std::nullopt;
    }
    // Digits only, no leading zero: "alpha_01" is not the CSV's name for alpha_1.
    if (number.empty() || number.size() > 3 || number.front() == '0') return std::nullopt;
    for (const char c : number)
        if (c < '0' || c > '9') return std::nullopt;
    int tube = 0;
    std::from_chars(number.data(), number.data() + number.size(), tube);
    if (tube < 1 || tube > maxTube) return std::nullopt;
    dof.tube = tube;
    return dof;
}

}  // namespace ctr::devices
