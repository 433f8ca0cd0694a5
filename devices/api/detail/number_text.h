#pragma once
// Numbers as text for settings, URIs and the GRBL axis map (private to ctr_devices): strict
// parsing (std::from_chars: the whole text, no white space, no '+', no "nan"/"inf") and the
// shortest text that reads back to the same double (std::to_chars), so that a value written into
// a URI or a map reads back bit for bit.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

namespace ctr::devices::detail {

/// Why a text is not a number, or empty if it is one.
enum class NumberTextError { None, Empty, NotANumber, OutOfRange, NotFinite };

/// The finite double that `text` spells exactly (decimal or exponent form), or the reason.
inline NumberTextError parseDouble(std::string_view text, double& out) {
    if (text.empty()) return NumberTextError::Empty;
    double value = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value, std::chars_format::general);
    if (ec == std::errc::result_out_of_range) return NumberTextError::OutOfRange;
    if (ec != std::errc() || ptr != end) return NumberTextError::NotANumber;
    if (!std::isfinite(value)) return NumberTextError::NotFinite;
    out = value;
    return NumberTextError::None;
}

/// The integer that `text` spells in decimal (an optional '-', digits, nothing else).
inline NumberTextError parseInt64(std::string_view text, std::int64_t& out) {
    if (text.empty()) return NumberTextError::Empty;
    std::int64_t value = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value, 10);
    if (ec == std::errc::result_out_of_range) return NumberTextError::OutOfRange;
    if (ec != std::errc() || ptr != end) return NumberTextError::NotANumber;
    out = value;
    return NumberTextError::None;
}

/// The shortest decimal text that std::from_chars reads back to exactly `value` ("1000",
/// "0.015", "1e-05"); "nan" / "inf" / "-inf" for those.
inline std::string formatDouble(double value) {
    char buffer[64];
    const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
    if (ec != std::errc()) return "?";
    return std::string(buffer, ptr);
}

/// A number for a message: the shortest exact fixed-point text when it is at most 20
/// characters ("200000", "0.00025", "9000000000000000"), else formatDouble ("1e-300"), so that
/// no message shows "2e+05" for 200000.
inline std::string formatReadable(double value) {
    char buffer[400];
    const auto [ptr, ec] =
        std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed);
    if (ec == std::errc() && ptr - buffer <= 20) return std::string(buffer, ptr);
    return formatDouble(value);
}

inline std::string formatInt64(std::int64_t value) {
    return std::to_string(value);
}

}  // namespace ctr::devices::detail
