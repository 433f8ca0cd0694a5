// Speed of the Cosserat-rod model (ctr/cosserat.h). Targets (issue): forward solve of the
// two-tube example robot with a tip load, warm started, >= 1,000 solves/s on one core (a public
// C++ solver with a finite-difference Jacobian takes ~1.7 ms per warm solve at 50 nodes per
// segment); inverse solve >= 2,000 solves/s. items_per_second is solves per second.
// "Warm, tracking" moves the outer tube by `mdeg` millidegrees and the load by 1 % per solve,
// as a stream of samples would; "warm, same" repeats one input (one integration confirms it).
// Counters: its = Newton iterations and ints = integrations per solve (the resolution check's
// plain integration with halved steps included); tipErr_m = tip distance from an adaptive
// solution at tolerances 1e-12 (accuracy at that step count); res_m = the solver's own
// resolution estimate (CosseratSolution::resolution). The warm and inverse rows run with the
// solution checks (issue 8: resolution, conditioning and strain, the defaults; last argument
// 1), without any (0) and without the strain check alone (2), so that their cost stays
// visible.
// Run: build/h-coss/bench/bench_cosserat --benchmark_repetitions=5
// --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ctr/cosserat.h"
#include "test_robots.h"

namespace {

using namespace ctr;

constexpr double kPi = 3.14159265358979323846;

const Robot& twoTube() {
    static const Robot r = test::paperTwoTubeRobot(true);
    return r;
}

Configuration baseConfiguration() {
    Configuration q = Configuration::home(2);
    q.alpha[1] = kPi / 2;
    return q;
}

TipLoad baseLoad() {
    TipLoad load;
    load.force_B = Vec3(0.05, -0.02, 0.01);
    return load;
}

/// checks: 1 all (the defaults), 0 none, 2 all but the strain check.
CosseratOptions options(int steps, bool adaptive = false, long checks = 1) {
    CosseratOptions o;
    o.stepsPerSegment = steps > 0 ? steps : 50;  // 0 in the argument lists: adaptive rows
    o.integrator = adaptive ? Integrator::Rk45 : Integrator::Rk4;
    if (checks == 0) {
        o.resolutionTolerance = std::numeric_limits<double>::infinity();
        o.singularTolerance = 0;
    }
    if (checks != 1) o.strainCheck = false;
    return o;
}

/// Tip of a very fine adaptive solution, for the accuracy counter.
Vec3 referenceTip(const Configuration& q, const TipLoad& load) {
    CosseratOptions o = options(50, true);
    o.relTolerance = o.absTolerance = 1e-12;
    CosseratWorkspace ws(twoTube(), o);
    return solveForward(twoTube(), q, load, ws).tipPose_B.p;
}

void report(benchmark::State& state, long iterations, long integrations, double tipError) {
    const double n = static_cast<double>(state.iterations());
    state.SetItemsProcessed(state.iterations());
    state.counters["its"] = static_cast<double>(iterations) / n;
    state.counters["ints"] = static_cast<double>(integrations) / n;
    if (tipError >= 0) state.counters["tipErr_m"] = tipError;
}

// args: steps per segment (RK4), adaptive (1: RK45)
void BM_ForwardCold(benchmark::State& state) {
    const Robot& r = twoTube();
    CosseratWorkspace ws(r, options(static_cast<int>(state.range(0)), state.range(1) != 0));
    const Configuration q = baseConfiguration();
    const TipLoad load = baseLoad();
    long its = 0, ints = 0;
    Vec3 tip = Vec3::Zero();
    for (auto _ : state) {
        ws.clearWarmStart();
        const CosseratSolution& sol = solveForward(r, q, load, ws);
        if (!sol.converged) state.SkipWithError("not converged");
        its += sol.iterations;
        ints += sol.integrations;
        tip = sol.tipPose_B.p;
        benchmark::DoNotOptimize(tip);
    }
    report(state, its, ints, (tip - referenceTip(q, load)).norm());
    state.counters["res_m"] = ws.solution.resolution;
}
BENCHMARK(BM_ForwardCold)
    ->Args({20, 0})
    ->Args({50, 0})
    ->Args({100, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kMicrosecond);

// args: steps per segment, millidegrees of outer-tube rotation per solve (0: same input),
// adaptive, checks (1: all, 0: no resolution, conditioning and strain checks, 2: no strain check)
void BM_ForwardWarm(benchmark::State& state) {
    const Robot& r = twoTube();
    CosseratWorkspace ws(
        r, options(static_cast<int>(state.range(0)), state.range(2) != 0, state.range(3)));
    Configuration q = baseConfiguration();
    TipLoad load = baseLoad();
    const double step = static_cast<double>(state.range(1)) * 1e-3 * kPi / 180;
    solveForward(r, q, load, ws);
    long its = 0, ints = 0, k = 0;
    for (auto _ : state) {
        if (step > 0) {
            q.alpha[1] = kPi / 2 + std::fmod(static_cast<double>(++k) * step, 2 * kPi);
            load.force_B.x() = 0.05 * (1.0 + 0.2 * std::sin(0.05 * static_cast<double>(k)));
        }
        const CosseratSolution& sol = solveForward(r, q, load, ws);
        if (!sol.converged) state.SkipWithError("not converged");
        its += sol.iterations;
        ints += sol.integrations;
        benchmark::DoNotOptimize(sol.tipPose_B.p);
    }
    report(state, its, ints, -1);
}
BENCHMARK(BM_ForwardWarm)
    ->Args({50, 0, 0, 1})
    ->Args({50, 0, 0, 2})
    ->Args({50, 0, 0, 0})
    ->Args({50, 100, 0, 1})
    ->Args({50, 1000, 0, 1})
    ->Args({50, 1000, 0, 2})
    ->Args({50, 1000, 0, 0})
    ->Args({20, 1000, 0, 1})
    ->Args({100, 1000, 0, 1})
    ->Args({0, 1000, 1, 1})
    ->Args({0, 1000, 1, 2})
    ->Args({0, 1000, 1, 0})
    ->Unit(benchmark::kMicrosecond);

/// Base wrenches of a tracking sequence (forward solves), for the inverse benchmarks.
struct Sequence {
    std::vector<Configuration> q;
    std::vector<Wrench> w;
};
const Sequence& sequence(double stepRad) {
    static Sequence small, large;
    Sequence& s = stepRad < 0.01 ? small : large;
    if (!s.q.empty()) return s;
    CosseratWorkspace ws(twoTube(), options(50));
    Configuration q = baseConfiguration();
    TipLoad load = baseLoad();
    for (int k = 0; k < 720; ++k) {
        q.alpha[1] = kPi / 2 + std::fmod(k * stepRad, 2 * kPi);
        load.force_B.x() = 0.05 * (1.0 + 0.2 * std::sin(0.05 * k));
        s.q.push_back(q);
        s.w.push_back(solveForward(twoTube(), q, load, ws).base_B);
    }
    return s;
}

// args: steps per segment, millidegrees per solve (0: same input), cold (1: clear warm start),
// checks (1: all, 0: no resolution, conditioning and strain checks, 2: no strain check)
void BM_Inverse(benchmark::State& state) {
    const Robot& r = twoTube();
    CosseratWorkspace ws(r, options(static_cast<int>(state.range(0)), false, state.range(3)));
    const long mdeg = state.range(1);
    const bool cold = state.range(2) != 0;
    const Sequence& seq = sequence(static_cast<double>(mdeg > 0 ? mdeg : 1000) * 1e-3 * kPi / 180);
    long its = 0, ints = 0;
    std::size_t k = 0;
    solveInverse(r, seq.q[0], seq.w[0], ws);
    for (auto _ : state) {
        if (mdeg > 0) k = (k + 1) % seq.q.size();
        if (cold) ws.clearWarmStart();
        const CosseratSolution& sol = solveInverse(r, seq.q[k], seq.w[k], ws);
        if (!sol.converged) state.SkipWithError("not converged");
        its += sol.iterations;
        ints += sol.integrations;
        benchmark::DoNotOptimize(sol.tipPose_B.p);
    }
    report(state, its, ints, -1);
}
BENCHMARK(BM_Inverse)
    ->Args({50, 0, 1, 1})
    ->Args({50, 1000, 1, 1})
    ->Args({50, 0, 0, 1})
    ->Args({50, 0, 0, 2})
    ->Args({50, 0, 0, 0})
    ->Args({50, 100, 0, 1})
    ->Args({50, 1000, 0, 1})
    ->Args({50, 1000, 0, 2})
    ->Args({50, 1000, 0, 0})
    ->Unit(benchmark::kMicrosecond);

// One integration with its variational equations (the unit of work of a Newton iteration).
void BM_Integration(benchmark::State& state) {
    const Robot& r = twoTube();
    CosseratWorkspace ws(r, options(static_cast<int>(state.range(0))));
    const Configuration q = baseConfiguration();
    const TipLoad load = baseLoad();
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    Eigen::VectorXd x(4), res;
    Eigen::MatrixXd J;
    x << sol.base_B.moment.x(), sol.base_B.moment.y(), sol.baseTorsion[0], sol.baseTorsion[1];
    for (auto _ : state) {
        evaluateForwardShooting(r, q, load, x, ws, res, J);
        benchmark::DoNotOptimize(J.data());
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Integration)->Arg(50)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
