// Fuzz target: sweep plans (ctr::parseSweepPlan, core/src/sweep_plan.cpp; docs/sweep.md).
// Properties:
//  - the only exception that leaves parseSweepPlan is ctr::SweepPlanError (nlohmann's own, a
//    bad_alloc from a grid too large to expand, anything else escaping is a bug);
//  - its message is one short printable line naming the file;
//  - a plan that parsed keeps its own rules: 1..kMaxTubes tubes, every configuration of that
//    tube count with finite values in range (alpha within 1000 rad, beta in [-5, 0] m), at
//    least one configuration and at most kMaxEntries holds, settle and average in range, and
//    entryOfHold() a permutation of each pass.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "ctr/sweep_plan.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    ctr::SweepPlan plan;
    try {
        plan = ctr::parseSweepPlan(text, "fuzz.json");
    } catch (const ctr::SweepPlanError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SweepPlanError message: %s", e.what());
        FUZZ_CHECK(std::string(e.what()).rfind("fuzz.json: ", 0) == 0, "no file named: %s", e.what());
        return 0;
    }
    using L = ctr::SweepPlanLimits;
    FUZZ_CHECK(plan.tubes >= 1 && plan.tubes <= ctr::kMaxTubes, "tubes %d", plan.tubes);
    FUZZ_CHECK(!plan.configurations.empty(), "no configuration");
    FUZZ_CHECK(plan.holdCount() <= L::kMaxEntries, "%zu holds", plan.holdCount());
    FUZZ_CHECK(plan.settleS >= 0 && plan.settleS <= L::kMaxSeconds, "settle %g", plan.settleS);
    FUZZ_CHECK(plan.averageS > 0 && plan.averageS <= L::kMaxSeconds, "average %g", plan.averageS);
    for (const ctr::Configuration& q : plan.configurations) {
        FUZZ_CHECK(q.tubeCount == plan.tubes, "tube count %d", q.tubeCount);
        for (int i = 0; i < q.tubeCount; ++i) {
            const double a = q.alpha[static_cast<std::size_t>(i)], b = q.beta[static_cast<std::size_t>(i)];
            FUZZ_CHECK(std::isfinite(a) && std::abs(a) <= L::kMaxAngle, "alpha %g", a);
            FUZZ_CHECK(std::isfinite(b) && b <= 0 && b >= -L::kMaxTranslation, "beta %g", b);
        }
    }
    const std::size_t n = plan.configurations.size();
    std::vector<int> seen(n, 0);
    for (std::size_t k = 0; k < plan.holdCount(); ++k) {
        const std::size_t e = plan.entryOfHold(k);
        FUZZ_CHECK(e < n, "entry %zu of %zu", e, n);
        ++seen[e];
    }
    for (const int s : seen) FUZZ_CHECK(s == plan.repeats, "an entry held %d times, not %d", s, plan.repeats);
    return 0;
}
