#pragma once
/// A simulated robot rig: what a real rig produces, computed from the Cosserat forward model
/// (cosserat.h). Wrench samples in the sensor frame at a chosen rate with bias, white noise and
/// cross-coupling; the tube configuration from a script; tracked marker positions with tracker
/// noise and occasional dropouts. Deterministic for a given seed. The app's built-in default
/// source and the fixture for end-to-end tests.
///
/// Time is simulated, not wall-clock: samples are pulled in order (nextWrench, markersAt). The
/// script is piecewise constant at the model rate at most: a hold is solved once, a ramp is
/// split into holds of 1 / modelRateHz. Each hold's forward solution is computed once, warm
/// started from the previous one.

#include <array>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "ctr/cosserat.h"
#include "ctr/samples.h"

namespace ctr {

/// One piece of a script: hold (or ramp to) a configuration and tip load for `duration`.
struct ScriptStep {
    double duration = 1.0;   ///< s, > 0
    Configuration q;         ///< configuration at the end of the step
    Vec3 tipForce_W = Vec3::Zero();  ///< N, world frame (a hanging mass: m g_W)
    bool ramp = false;       ///< move linearly from the previous step's values (else jump)
};

struct SimulationScript {
    std::vector<ScriptStep> steps;
    bool loop = true;  ///< start again after the last step

    double duration() const;

    /// The paper's kind of sweep: the outermost tube's alpha in steps from -pi/2 to pi/2
    /// (`angleSteps` values), each held `hold` seconds with no load, then with 15 g and 25 g
    /// hanging at the tip (weight along g_W). Other tubes at alpha = 0, all fully extended.
    static SimulationScript paperSweep(const Robot& robot, int angleSteps = 7, double hold = 1.0);
    /// A single hold of one configuration and load, forever.
    static SimulationScript constant(const Configuration& q, const Vec3& tipForce_W = Vec3::Zero());
};

struct SimulatorOptions {
    double sampleRateHz = 1000.0;  ///< wrench samples per second, 1..8000
    double modelRateHz = 100.0;    ///< ramps are split into holds this often, 1..1000
    /// Sensor: raw_S = C (true wrench in S) + bias + noise (each noise component independent).
    Vec6 bias_S = Vec6::Zero();            ///< N, N·m
    Vec6 noiseStd_S = Vec6::Zero();        ///< N, N·m, standard deviation per axis
    Eigen::Matrix<double, 6, 6> coupling = Eigen::Matrix<double, 6, 6>::Identity();
    /// Markers (world frame): `markerCount` along the centreline every `markerSpacing` back
    /// from the tip, Gaussian noise per axis, each dropped with `dropProbability` per frame.
    int markerCount = 15;
    double markerSpacing = 0.005;     ///< m
    double markerNoiseStd = 0.235e-3; ///< m, the paper's tracker
    double dropProbability = 0.02;
    std::uint64_t seed = 1;
    CosseratOptions model;            ///< the forward model (gravity on by default)
};

/// Typical F/T sensor imperfections for the demo (a few mN / uN·m of noise, a small bias and
/// 1 % cross-coupling).
SimulatorOptions realisticSensorOptions();

/// What the simulator knows is true at a time: the hold's configuration, load and solution.
struct SimulatedTruth {
    double t = 0;
    Configuration q;
    Vec3 tipForce_W = Vec3::Zero();
    Wrench base_B;                 ///< the model's base wrench (before the sensor's errors)
    const CosseratSolution* solution = nullptr;  ///< valid until the next call that advances
};

class RobotSimulator {
public:
    /// Throws std::invalid_argument naming the field for options or a script out of range
    /// (empty script, non-positive duration, an invalid configuration in a step: the message
    /// names the step and the tube), RobotError for an invalid robot.
    RobotSimulator(const Robot& robot, SimulationScript script, SimulatorOptions options = {});

    const Robot& robot() const { return m_robot; }
    const SimulatorOptions& options() const { return m_options; }
    const SimulationScript& script() const { return m_script; }

    /// The next wrench sample, at t = k / sampleRateHz. Solves the model when t enters a new
    /// hold. Returns false (and leaves `out` alone) when a non-looping script has ended or the
    /// model did not converge for that hold (see lastStatus()).
    bool nextWrench(WrenchSample& out);
    /// Configuration commanded at time t (the script's value; ramps interpolated per hold).
    Configuration configurationAt(double t) const;
    /// Marker positions at time t (solves the hold if needed). Time must not go backwards
    /// between calls of nextWrench/markersAt/truthAt by more than one hold.
    bool markersAt(double t, MarkerFrame& out);
    /// The true state at time t.
    bool truthAt(double t, SimulatedTruth& out);

    CosseratStatus lastStatus() const { return m_lastStatus; }
    long samplesProduced() const { return m_sample; }

private:
    struct Hold {
        long index = -1;
        Configuration q;
        Vec3 tipForce_W = Vec3::Zero();
    };
    Hold holdAt(double t) const;
    bool solveHold(const Hold& h);

    Robot m_robot;
    SimulationScript m_script;
    SimulatorOptions m_options;
    CosseratWorkspace m_ws;
    Backbone m_fine;  ///< the hold's centreline every 0.5 mm (cubic Hermite), for the markers
    std::vector<double> m_stepStart;  ///< start time of each script step
    long m_solvedHold = -1;
    bool m_solvedOk = false;
    Wrench m_base_B;
    CosseratStatus m_lastStatus = CosseratStatus::Converged;
    long m_sample = 0;
    std::mt19937_64 m_rngWrench, m_rngMarkers;
    std::normal_distribution<double> m_normal{0.0, 1.0};
    std::uniform_real_distribution<double> m_uniform{0.0, 1.0};
};

/// What an ideal sensor (no bias) reads for a base-frame wrench: the geometric inverse of
/// SensorCalibration::toBase, f_S = R_BS^T f_B, m_S = R_BS^T (m_B - p_BS x f_B). Adding the
/// calibration's tare gives the reading that toBase maps back to w_B exactly.
Wrench idealSensorReading(const SensorCalibration& calibration, const Wrench& w_B);

}  // namespace ctr
