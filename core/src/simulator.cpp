#include "ctr/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace ctr {

double SimulationScript::duration() const {
    double d = 0;
    for (const ScriptStep& s : steps) d += s.duration;
    return d;
}

SimulationScript SimulationScript::paperSweep(const Robot& robot, int angleSteps, double hold) {
    if (angleSteps < 1) throw std::invalid_argument("paperSweep: angleSteps must be >= 1");
    if (!(hold > 0)) throw std::invalid_argument("paperSweep: hold must be > 0 s");
    SimulationScript script;
    const int n = robot.tubeCount();
    const double g = robot.gravity_W.norm() > 0 ? robot.gravity_W.norm() : 9.81;
    const Vec3 down = robot.gravity_W.norm() > 0 ? Vec3(robot.gravity_W.normalized())
                                                 : Vec3(0, 0, -1);
    const double masses[] = {0.0, 0.015, 0.025};  // kg: the paper's 15 g and 25 g loads
    for (int k = 0; k < angleSteps; ++k) {
        const double alpha =
            angleSteps == 1 ? 0.0 : -M_PI / 2 + M_PI * k / static_cast<double>(angleSteps - 1);
        for (double mass : masses) {
            ScriptStep step;
            step.duration = hold;
            step.q = Configuration::home(n);
            step.q.alpha[n - 1] = alpha;
            step.tipForce_W = mass * g * down;
            script.steps.push_back(step);
        }
    }
    return script;
}

SimulationScript SimulationScript::constant(const Configuration& q, const Vec3& tipForce_W) {
    SimulationScript script;
    ScriptStep step;
    step.duration = 1.0;
    step.q = q;
    step.tipForce_W = tipForce_W;
    script.steps.push_back(step);
    script.loop = true;
    return script;
}

SimulatorOptions realisticSensorOptions() {
    SimulatorOptions o;
    // A small 6-axis sensor: ~2 mN force noise, ~0.1 mN·m moment noise, a bias of a few
    // times that, and 1 % cross-coupling between axes.
    o.noiseStd_S << 2e-3, 2e-3, 3e-3, 1e-4, 1e-4, 0.5e-4;
    o.bias_S << 0.01, -0.005, 0.02, 0.0005, -0.0003, 0.0001;
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
            if (i != j) o.coupling(i, j) = 0.01 * (((i + 2 * j) % 3) - 1);
    return o;
}

Wrench idealSensorReading(const SensorCalibration& c, const Wrench& w_B) {
    Wrench s;
    s.force = c.R_BS.transpose() * w_B.force;
    s.moment = c.R_BS.transpose() * (w_B.moment - c.p_BS.cross(w_B.force));
    return s;
}

namespace {

constexpr double kFineSpacing = 0.5e-3;  // m

void check(bool ok, const std::string& field, const std::string& reason) {
    if (!ok) throw std::invalid_argument("SimulatorOptions." + field + ": " + reason);
}

}  // namespace

RobotSimulator::RobotSimulator(const Robot& robot, SimulationScript script,
                               SimulatorOptions options)
    : m_robot(robot),
      m_script(std::move(script)),
      m_options(options),
      m_ws(robot, options.model),
      m_rngWrench(options.seed),
      m_rngMarkers(options.seed ^ 0x9E3779B97F4A7C15ull) {
    check(std::isfinite(m_options.sampleRateHz) && m_options.sampleRateHz >= 1 &&
              m_options.sampleRateHz <= 8000,
          "sampleRateHz", "must be in 1..8000 Hz, got " + std::to_string(m_options.sampleRateHz));
    check(std::isfinite(m_options.modelRateHz) && m_options.modelRateHz >= 1 &&
              m_options.modelRateHz <= 1000,
          "modelRateHz", "must be in 1..1000 Hz, got " + std::to_string(m_options.modelRateHz));
    check(m_options.bias_S.allFinite() && m_options.noiseStd_S.allFinite() &&
              (m_options.noiseStd_S.array() >= 0).all() && m_options.coupling.allFinite(),
          "bias_S/noiseStd_S/coupling", "must be finite, noise >= 0");
    check(m_options.markerCount >= 0 && m_options.markerCount <= kMaxMarkers, "markerCount",
          "must be in 0.." + std::to_string(kMaxMarkers));
    check(std::isfinite(m_options.markerSpacing) && m_options.markerSpacing > 0, "markerSpacing",
          "must be > 0 m");
    check(std::isfinite(m_options.markerNoiseStd) && m_options.markerNoiseStd >= 0,
          "markerNoiseStd", "must be >= 0 m");
    check(m_options.dropProbability >= 0 && m_options.dropProbability <= 1, "dropProbability",
          "must be in [0, 1]");
    if (m_script.steps.empty()) throw std::invalid_argument("simulation script has no steps");
    double t = 0;
    for (size_t i = 0; i < m_script.steps.size(); ++i) {
        const ScriptStep& s = m_script.steps[i];
        if (!(std::isfinite(s.duration) && s.duration > 0))
            throw std::invalid_argument("simulation script step " + std::to_string(i + 1) +
                                        ": duration must be > 0 s");
        if (!s.tipForce_W.allFinite())
            throw std::invalid_argument("simulation script step " + std::to_string(i + 1) +
                                        ": tip force must be finite");
        const ConfigCheck c = checkConfiguration(m_robot, s.q);
        if (!c.ok())
            throw std::invalid_argument("simulation script step " + std::to_string(i + 1) + ": " +
                                        describe(c, m_robot, s.q));
        m_stepStart.push_back(t);
        t += s.duration;
    }
}

RobotSimulator::Hold RobotSimulator::holdAt(double t) const {
    const double total = m_script.duration();
    Hold h;
    if (t < 0) t = 0;
    long cycle = 0;
    if (t >= total) {
        if (!m_script.loop) return h;  // index -1: ended
        cycle = static_cast<long>(std::floor(t / total));
        t -= static_cast<double>(cycle) * total;
    }
    const auto it = std::upper_bound(m_stepStart.begin(), m_stepStart.end(), t);
    const size_t i = static_cast<size_t>(std::max<long>(0, (it - m_stepStart.begin()) - 1));
    const ScriptStep& step = m_script.steps[i];
    const double local = t - m_stepStart[i];
    // Holds are numbered uniquely across cycles: sub-holds of 1 / modelRate within a ramp.
    const long perStep = static_cast<long>(std::ceil(step.duration * m_options.modelRateHz)) + 1;
    long sub = 0;
    h.q = step.q;
    h.tipForce_W = step.tipForce_W;
    if (step.ramp) {
        const ScriptStep& prev = m_script.steps[i == 0 ? m_script.steps.size() - 1 : i - 1];
        sub = static_cast<long>(std::floor(local * m_options.modelRateHz));
        // The value at the end of the sub-hold, so the last one equals the step's target.
        const double f =
            std::min(1.0, (static_cast<double>(sub) + 1) / (step.duration * m_options.modelRateHz));
        for (int k = 0; k < h.q.tubeCount; ++k) {
            h.q.alpha[k] = prev.q.alpha[k] + f * (step.q.alpha[k] - prev.q.alpha[k]);
            h.q.beta[k] = prev.q.beta[k] + f * (step.q.beta[k] - prev.q.beta[k]);
        }
        h.tipForce_W = prev.tipForce_W + f * (step.tipForce_W - prev.tipForce_W);
    }
    h.index = (cycle * static_cast<long>(m_script.steps.size()) + static_cast<long>(i)) * perStep +
              sub;
    return h;
}

Configuration RobotSimulator::configurationAt(double t) const {
    const Hold h = holdAt(t);
    if (h.index < 0) return m_script.steps.back().q;
    return h.q;
}

bool RobotSimulator::solveHold(const Hold& h) {
    if (h.index < 0) return false;
    if (h.index == m_solvedHold) return m_solvedOk;
    TipLoad load;
    load.force_B = m_robot.X_WB.R.transpose() * h.tipForce_W;
    const CosseratSolution& sol = solveForward(m_robot, h.q, load, m_ws);
    m_lastStatus = sol.status;
    m_solvedHold = h.index;
    // The simulated robot is the physics: near a snap it still takes an equilibrium (the one the
    // solver found, resolved), so a NearSingular solution is a valid truth here; an estimator
    // must flag such a state, the simulator must not stop producing samples in it.
    // Likewise past a tube's strain limit (BeyondStrain, resolved by construction): the
    // model's answer is still the simulated robot's; the estimators downstream flag it.
    m_solvedOk = sol.converged || sol.status == CosseratStatus::BeyondStrain ||
                 (sol.status == CosseratStatus::NearSingular &&
                  sol.resolution <= m_ws.options().resolutionTolerance);
    if (m_solvedOk) {
        m_base_B = sol.base_B;
        // Markers interpolate linearly on this: chord sag (0.5 mm)^2 kappa / 8 < 1e-6 m for
        // kappa < 30 1/m, far below tracker noise.
        resampleCentreline(sol, kFineSpacing, m_fine);
    }
    return m_solvedOk;
}

bool RobotSimulator::nextWrench(WrenchSample& out) {
    const double t = static_cast<double>(m_sample) / m_options.sampleRateHz;
    if (!solveHold(holdAt(t))) return false;
    const Wrench ideal = idealSensorReading(m_robot.sensor, m_base_B);
    Vec6 raw = m_options.coupling * ideal.toVec6() + m_options.bias_S;
    for (int i = 0; i < 6; ++i)
        if (m_options.noiseStd_S[i] > 0) raw[i] += m_options.noiseStd_S[i] * m_normal(m_rngWrench);
    out.sequence = m_sample;
    out.t = t;
    out.raw_S = Wrench::fromVec6(raw);
    ++m_sample;
    return true;
}

bool RobotSimulator::truthAt(double t, SimulatedTruth& out) {
    const Hold h = holdAt(t);
    if (!solveHold(h)) return false;
    out.t = t;
    out.q = h.q;
    out.tipForce_W = h.tipForce_W;
    out.base_B = m_base_B;
    out.solution = &m_ws.solution;
    return true;
}

bool RobotSimulator::markersAt(double t, MarkerFrame& out) {
    SimulatedTruth truth;
    if (!truthAt(t, truth)) return false;
    const Backbone& fine = m_fine;
    const double sTip = fine.s[fine.count - 1];
    out.t = t;
    out.count = 0;
    for (int k = 0; k < m_options.markerCount; ++k) {
        const double s = sTip - k * m_options.markerSpacing;
        if (s < 0) break;
        // Samples are kFineSpacing apart from the base (the last one is the tip).
        const int a = std::min(fine.count - 2, static_cast<int>(s / kFineSpacing));
        const double span = fine.s[a + 1] - fine.s[a];
        const double f = span > 0 ? std::clamp((s - fine.s[a]) / span, 0.0, 1.0) : 0.0;
        const Vec3 p_B = (1 - f) * fine.p_B[a] + f * fine.p_B[a + 1];
        Vec3 p_W = m_robot.X_WB.apply(p_B);
        for (int i = 0; i < 3; ++i) p_W[i] += m_options.markerNoiseStd * m_normal(m_rngMarkers);
        if (m_uniform(m_rngMarkers) < m_options.dropProbability)
            p_W.setConstant(std::numeric_limits<double>::quiet_NaN());
        out.p_W[out.count] = p_W;
        out.s[out.count] = s;
        ++out.count;
    }
    return true;
}

}  // namespace ctr
