// Fuzz target: ctrsense-cli's number, list and unit parsers (app/cli/cli_parse.cpp).
// The first input byte picks the parser (and its parameters), the rest is the text:
//   0 parseQuantity (byte 1 picks the Quantity)   4 parseInt (bytes 1-2 pick min and max)
//   1 splitList                                   5 parseFilter
//   2 parseConfiguration (byte 1: tube count)     6 parseScheme
//   3 parseWrench                                 7 parseImageSize (1..3840 x 1..2160)
// Properties: the only exception is ctr::cli::UsageError, its message one short printable
// line; parseQuantity's result is finite, and with a unit suffix it is the plain number times
// the unit's factor; parseInt's result is in [min, max]; splitList keeps every comma and trims
// every item; configurations, wrenches and filters hold finite values in their ranges.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "cli.h"
#include "fuzz_check.h"

namespace cli = ctr::cli;

namespace {

constexpr std::array<cli::Quantity, 5> kQuantities{cli::Quantity::Angle, cli::Quantity::Length,
                                                   cli::Quantity::Force, cli::Quantity::Moment,
                                                   cli::Quantity::Frequency};

/// Limits for parseInt: typical ones (1..8 filter order, 1..100000 links) and the extremes.
constexpr std::array<int, 8> kLimits{INT32_MIN, -1000, -1, 0, 1, 8, 100000, INT32_MAX};

bool isTrimmed(std::string_view s) {
    return s.empty() || (s.front() != ' ' && s.front() != '\t' && s.back() != ' ' &&
                         s.back() != '\t');
}

void checkQuantity(std::string_view text, cli::Quantity q) {
    const double v = cli::parseQuantity(text, q, "value");
    FUZZ_CHECK(std::isfinite(v), "parseQuantity gave %g", v);
    // With a unit: the same number without the unit, scaled by the unit's factor.
    std::string s(text);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.pop_back();
    std::size_t letters = 0;
    while (letters < s.size()) {
        const char c = s[s.size() - 1 - letters];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'))) break;
        ++letters;
    }
    if (letters == 0) return;
    const std::string unit = s.substr(s.size() - letters);
    const std::string number = s.substr(0, s.size() - letters);
    double plain = 0;
    try {
        plain = cli::parseQuantity(number, q, "value");
    } catch (const cli::UsageError&) {
        return;  // e.g. "1e5" parsed as "1" + unit "e"? Then the unit was letters of the number
    }
    double factor = 0;
    if (unit == "rad" || unit == "m" || unit == "N" || unit == "Nm" || unit == "Hz") {
        FUZZ_CHECK(v == plain, "%s: %.17g, plain %.17g", unit.c_str(), v, plain);
        return;
    }
    if (unit == "deg") factor = 3.141592653589793238462643383279502884 / 180;
    else if (unit == "mm" || unit == "Nmm") factor = 1e-3;
    else if (unit == "kHz") factor = 1e3;
    else FUZZ_CHECK(false, "unit '%s' accepted", unit.c_str());
    const double expected = plain * factor;
    FUZZ_CHECK(std::abs(v - expected) <= 1e-15 * std::abs(expected) + 1e-300,
               "%s: %.17g, expected %.17g", unit.c_str(), v, expected);
}

void run(std::uint8_t selector, std::uint8_t param, std::uint8_t param2, std::string_view text) {
    switch (selector % 8) {
        case 0:
            checkQuantity(text, kQuantities[param % kQuantities.size()]);
            break;
        case 1: {
            const auto items = cli::splitList(text);
            std::size_t commas = 0;
            for (char c : text) commas += c == ',';
            FUZZ_CHECK(items.size() == commas + 1, "%zu items for %zu commas", items.size(),
                       commas);
            for (std::string_view item : items) {
                FUZZ_CHECK(isTrimmed(item), "item not trimmed");
                FUZZ_CHECK(item.find(',') == std::string_view::npos, "item holds a comma");
                // Views into the text, not copies of something else.
                FUZZ_CHECK(item.empty() || (item.data() >= text.data() &&
                                            item.data() + item.size() <= text.data() + text.size()),
                           "item outside the text");
            }
            break;
        }
        case 2: {
            const int tubes = static_cast<int>(param % 10);  // 0 and 9 are refused
            const ctr::Configuration q = cli::parseConfiguration(text, tubes);
            FUZZ_CHECK(tubes >= 1 && tubes <= ctr::kMaxTubes, "accepted %d tubes", tubes);
            FUZZ_CHECK(q.tubeCount == tubes, "tubeCount %d, asked %d", q.tubeCount, tubes);
            for (int i = 0; i < tubes; ++i) {
                const auto k = static_cast<std::size_t>(i);
                FUZZ_CHECK(std::isfinite(q.alpha[k]) && std::isfinite(q.beta[k]),
                           "tube %d: %g, %g", i, q.alpha[k], q.beta[k]);
            }
            break;
        }
        case 3: {
            const ctr::Wrench w = cli::parseWrench(text);
            FUZZ_CHECK(w.allFinite(), "wrench not finite");
            break;
        }
        case 4: {
            int lo = kLimits[param % kLimits.size()];
            int hi = kLimits[param2 % kLimits.size()];
            if (lo > hi) std::swap(lo, hi);
            const int v = cli::parseInt(text, lo, hi, "value");
            FUZZ_CHECK(v >= lo && v <= hi, "%d outside %d..%d", v, lo, hi);
            break;
        }
        case 5: {
            const cli::FilterSpec f = cli::parseFilter(text);
            FUZZ_CHECK(f.order >= 1 && f.order <= 8, "order %d", f.order);
            FUZZ_CHECK(std::isfinite(f.cutoffHz) && f.cutoffHz > 0, "cutoff %g", f.cutoffHz);
            break;
        }
        case 6: {
            const ctr::Scheme s = cli::parseScheme(text);
            FUZZ_CHECK(text == ctr::toString(s), "scheme %d", static_cast<int>(s));
            break;
        }
        case 7: {
            const cli::ImageSize z = cli::parseImageSize(text, 1, 1, 3840, 2160, "--size");
            FUZZ_CHECK(z.width >= 1 && z.width <= 3840 && z.height >= 1 && z.height <= 2160, "%dx%d", z.width,
                       z.height);
            break;
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 3) return 0;
    const std::string_view text(reinterpret_cast<const char*>(data) + 3, size - 3);
    try {
        run(data[0], data[1], data[2], text);
    } catch (const cli::UsageError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 512), "UsageError message: %s", e.what());
    }
    return 0;
}
