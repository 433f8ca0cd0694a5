// Fuzz target: "ctrsense-cli estimate ..." option parsing (cli::parseEstimateArgs,
// app/cli/cli_parse.cpp). The input is the argument list, arguments separated by NUL bytes
// (as they would arrive in argv; at most 64 of them).
// Properties: the only exception is ctr::cli::UsageError, its message one short printable
// line; parsed arguments obey the documented rules (a robot path unless --help, one estimate
// or a stream and never both, the stream with --out, links in range, a valid filter).
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "cli.h"
#include "fuzz_check.h"

namespace cli = ctr::cli;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::vector<std::string> args;
    const char* p = reinterpret_cast<const char*>(data);
    const char* const end = p + size;
    while (p < end && args.size() < 64) {
        const char* q = p;
        while (q < end && *q != '\0') ++q;
        args.emplace_back(p, q);
        p = q + 1;
    }

    cli::EstimateArgs a;
    try {
        a = cli::parseEstimateArgs(args);
    } catch (const cli::UsageError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 512), "UsageError message: %s", e.what());
        return 0;
    }
    FUZZ_CHECK(a.estimator.linksPerSegment >= 1 &&
                   a.estimator.linksPerSegment <= ctr::kMaxLinksPerSegment,
               "links %d", a.estimator.linksPerSegment);
    if (a.filter) {
        FUZZ_CHECK(a.filter->order >= 1 && a.filter->order <= 8, "order %d", a.filter->order);
        FUZZ_CHECK(std::isfinite(a.filter->cutoffHz) && a.filter->cutoffHz > 0, "cutoff %g",
                   a.filter->cutoffHz);
    }
    if (a.help) return 0;
    FUZZ_CHECK(!a.robotPath.empty(), "no robot path");
    const bool single = a.configText || a.wrenchText;
    if (a.isStream()) {
        FUZZ_CHECK(!single, "a stream mixed with a single estimate");
        FUZZ_CHECK(a.wrenchCsv && !a.wrenchCsv->empty() && a.configCsv && !a.configCsv->empty(),
                   "a stream without both CSV files");
        FUZZ_CHECK(a.outPath && !a.outPath->empty(), "a stream without --out");
    } else {
        FUZZ_CHECK(a.configText && a.wrenchText, "one estimate without --config and --wrench");
        FUZZ_CHECK(!a.filter, "--filter without a stream");
    }
    if (a.outPath) FUZZ_CHECK(!a.outPath->empty(), "empty --out");
    return 0;
}
