#pragma once
/// The geometrically exact Cosserat-rod model of concentric tube robots (Rucker, Jones & Webster,
/// "A geometrically exact model for externally loaded concentric-tube continuum robots",
/// IEEE T-RO 26(5), 2010): CONVENTIONS.md "Reference model". Two uses:
///  - solveForward: known loads (tip force and moment, point forces, own weight) -> shape, base
///    wrench and torsions. A boundary value problem solved by shooting.
///  - solveInverse: a measured base wrench -> shape and tip load (the "cosserat" estimator, a
///    second, slower estimator next to Algorithm 1). Only the base torsions are unknown.
///
/// Model (the paper's, with the frame and pre-curvature convention of CONVENTIONS.md). The
/// backbone frame R(s) (reported as R_B) starts at R(0) = I and is carried by the innermost
/// tube's torsion: R' = R [u]x with u = (u_x, u_y, u_1z). Tube i's material frame is
/// R Rot_z(psi_i): psi_1 is constant and psi_i' = u_iz - u_1z. In its material frame tube i has
/// pre-curvature u*_i = kappa_i (0, 1, 0) on its curved part, 0 on its straight part, so at
/// psi_i = alpha_i it bends toward (cos alpha_i, sin alpha_i, 0) of B. With the internal force n
/// and moment m in B (force of the distal part on the proximal part):
///   p' = R e_z,  n' = -rho A g_B (sum over the tubes present),  m' = -p' x n,
///   (u_x, u_y) = [(R^T m)_xy + sum_i E_i I_i Rot_z(psi_i) u*_i] / sum_i E_i I_i
///   u_iz' = (E_i I_i / G_i J_i) (u_ix u*_iy - u_iy u*_ix)
/// with u_i = Rot_z(psi_i)^T u tube i's bending in its own frame (sums over the tubes present).
/// The first is the moment balance solved for the shared bending, the second each tube's own
/// torsional balance (frictionless tubes exchange no torque about z); the paper writes the
/// bending as an ODE for u, here m is the state and u follows algebraically. The torsional part
/// of the moment is carried by the tubes' torsions, (R^T m)_z = sum_i G_i J_i u_iz; the two
/// equations keep it so.
///
/// Behind the base (s in [beta_i, 0]) a tube is held straight and only twists, so its torsion
/// there is constant, u_iz(0), and the actuator, which turns tube i at its proximal end
/// s = beta_i, sets psi_i(0) = alpha_i - beta_i u_iz(0). A tube that does not reach in front of
/// the base (beta_i + L_i <= 0) carries no load and is left out (torsion 0, angle alpha_i).
///
/// Boundary conditions: at the tip (tube 1's distal end) n = F_tip and m = M_tip; at the distal
/// end of every other tube its torsional moment vanishes, u_iz(beta_i + L_i) = 0. A point force
/// at arc length s_k makes n jump: n(s_k-) = n(s_k+) + F_k. All states are continuous across the
/// break points (tube ends, straight/curved transitions); u_x, u_y jump with the stiffness.
///
/// Model / workspace / algorithm, as estimator.h: the Robot is immutable, a CosseratWorkspace is
/// sized once per robot and options (one per thread) and keeps the warm start, and the solve
/// functions write into it. Setup errors throw; solving never throws and reports a status.
/// Solves never allocate (the workspace is sized once; tst_cosserat counts every malloc).
///
/// Numerics: classical RK4 with a fixed number of steps between break points, or adaptive
/// Dormand-Prince 5(4). The variational equations are integrated with the state (the same
/// stages), so the shooting Jacobian is the exact derivative of the discrete map and Newton
/// converges quadratically; steps are backtracked until the residual decreases. RK45 adapts its
/// mesh at the start of a solve and keeps it while Newton iterates (a residual that jumps with
/// the mesh would stall Newton), re-adapting once at the solution if it moved far.
///
/// Converged is not enough (issue 8): under large loads the discrete shooting problem has
/// solutions that are artefacts of the mesh, and where the Jacobian is near-singular (snapping,
/// several equilibria) a converged solution need not be the robot's. So a converged solution is
/// checked twice before it is reported Converged:
///  - resolution: one more plain integration (no variational equations) from the converged
///    unknowns with every step halved; if the tip moves more than
///    CosseratOptions::resolutionTolerance the status is Unresolved;
///  - conditioning: the smallest singular value of the dimensionless shooting Jacobian at the
///    solution (CosseratSolution::conditioning); below CosseratOptions::singularTolerance the
///    status is NearSingular;
///  - validity (CONVENTIONS.md "Validity", the rule Algorithm 1 applies): at every node, for
///    every tube present there, its bending strain eps_i = r_i |u_i,xy - u*_i,xy| (r_i the
///    outer radius, u_i = Rot_z(psi_i)^T u its bending in its own frame, u*_i its
///    pre-curvature); if the largest eps_i / max_strain_i (CosseratSolution::strainRatio)
///    exceeds 1 the status is BeyondStrain. Under large loads the solver finds resolved,
///    well-conditioned equilibria far past the tubes' elastic limit (the two-tube example
///    under 1000 N): solutions of the model, but outside the envelope where it describes the
///    robot. Evaluated once per solve on the nodes (and on both sides of each break point,
///    where u jumps with the stiffness), not per Newton iteration.
/// Resolution and conditioning are reported in the solution whatever the status, so callers
/// can show them; the strain for every resolved converged solution (NearSingular included).

#include <array>
#include <chrono>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ctr/estimator.h"
#include "ctr/segments.h"
#include "ctr/status.h"

namespace ctr {

enum class Integrator {
    Rk4,   ///< classical Runge-Kutta, CosseratOptions::stepsPerSegment fixed steps per interval
    Rk45,  ///< Dormand-Prince 5(4), adaptive, CosseratOptions::relTolerance / absTolerance
};

/// How solveInverse treats the measured base moment's z component, which the model ties to the
/// base torsions: m_z(0) = sum_i G_i J_i u_iz(0) (R(0) = I, so the local z is B's z).
enum class InverseTorsion {
    /// Trust m_z: u_1z(0) = (m_z - sum_{i>1} G_i J_i u_iz(0)) / (G_1 J_1) eliminates one unknown;
    /// the other N - 1 torsions are solved against the outer tubes' torsion-free ends. The tip's
    /// torsional moment is then whatever m_z implies. The exact inverse of solveForward for any
    /// tip wrench (and for N = 1 a single integration, no iteration).
    MeasuredMz,
    /// Assume no torsional moment at the tip either: N unknowns against N end conditions
    /// (u_iz = 0 at every tube's distal end, tube 1's included) plus the measured m_z as one more
    /// least-squares row, weighted by CosseratOptions::mzWeight (Gauss-Newton). Exact for a
    /// consistent m_z and a tip load without torsional moment; with an m_z error, the smaller
    /// the weight, the more the estimate follows the torsion-free tip instead of the measurement.
    /// Converged when the Gauss-Newton correction changes the residual by < residualTolerance.
    TorsionFreeTip,
};

struct CosseratOptions {
    Integrator integrator = Integrator::Rk4;
    /// RK4: steps in each interval between consecutive break points (tube ends, straight/curved
    /// transitions, point forces); 1..kMaxCosseratSteps. At 50 the two-tube example's tip lies
    /// 5e-10 m from the converged solution (bench_cosserat); the error falls as steps^-4.
    int stepsPerSegment = 50;
    /// RK45: each step's local error e_k on the scaled state (p / L, R, m L / EI_0, psi, u_z L;
    /// L the tip arc length, EI_0 the bending stiffness at the base) satisfies
    /// |e_k| <= absTolerance + relTolerance |y_k|.
    double relTolerance = 1e-10;
    double absTolerance = 1e-10;
    /// RK45: most steps per integration; the node arrays are sized for it.
    int maxAdaptiveSteps = 5000;
    /// Newton (Gauss-Newton) iterations per Newton run, >= 1. A failed warm start is retried
    /// cold, a failed cold start by continuation, each run with this budget.
    int maxIterations = 30;
    /// If the cold start fails, follow the solution from the unloaded robot to the full load
    /// (every load scaled by lambda = 0 .. 1, at most 40 Newton runs).
    bool loadContinuation = true;
    /// Converged when the scaled residual norm (CosseratSolution::residual) is below this.
    double residualTolerance = 1e-10;
    bool gravity = true;     ///< include the tubes' own weight (the robot's g_W)
    int maxPointForces = 8;  ///< capacity for TipLoad::pointForces
    InverseTorsion inverseTorsion = InverseTorsion::MeasuredMz;
    double mzWeight = 1.0;  ///< TorsionFreeTip: weight of the m_z row, > 0
    /// Start from the last solution that was Converged or NearSingular (tracking a branch up to
    /// its fold is what the robot does); an Unresolved one is not kept, a mesh artefact would
    /// capture the next solves, nor a BeyondStrain one (outside the envelope).
    bool warmStart = true;
    /// Resolution check, m. A converged solution is integrated once more from its unknowns with
    /// every step halved (RK4: 2 stepsPerSegment steps per interval; RK45: each step of the
    /// adapted mesh split in two), without the variational equations; the tip's displacement
    /// is CosseratSolution::resolution. Above this tolerance the status is Unresolved.
    /// It estimates the tip's discretisation error: for RK4 in its asymptotic range (error as
    /// steps^-4) the halved-step tip moves by 15/16 of the reported tip's error from the same
    /// unknowns. The solution of the finer boundary value problem has its unknowns corrected
    /// as well, which the estimate leaves out: against a 10x finer solution the estimate is
    /// 0.94 of the true tip error for the inverse solve and 0.2 .. 2.6 of it for the forward
    /// solve (example robots, 5 .. 50 steps; tst_cosserat). Default 1e-5 m, the 0.01 mm
    /// accuracy required of the model (tst_cosserat's reference cases): at the default 50
    /// steps the example robots (two-tube nylon, three-tube NiTi, the 140 mm single tube),
    /// every rotation, retracted up to 50 mm, 0 .. 50 g at the tip, gravity on, measure at most
    /// 8e-9 m (RK4) and 3e-11 m (RK45), over 1000 times below. The check costs one plain
    /// integration with twice the steps: on the two-tube robot 0.7 of a forward Newton
    /// integration (with its variational equations), 1.1 of an inverse one; +23 % on a tracked
    /// forward solve, +36 % on a tracked inverse, +16 % on a tracked RK45 forward solve
    /// (instruction counts, bench_cosserat's tracking rows). Infinity turns the check off.
    double resolutionTolerance = 1e-5;
    /// Near-singular shooting Jacobian. The Jacobian is made dimensionless (its rows are
    /// moments scaled to bending angles, L / EI_0; the unknowns are scaled the same way: a base
    /// moment m as m L / EI_0, a base torsion u_iz as G_i J_i u_iz L / EI_0, so that a straight
    /// unloaded tube has singular values 1) and its smallest singular value is
    /// CosseratSolution::conditioning. Below this threshold the status is NearSingular: the
    /// solution sits at or next to a fold (snapping) or a branch point (buckling), where a
    /// tiny change of load, configuration or measurement moves it far or onto another
    /// equilibrium. Default 1e-2: forward solves of the example robots over the range above
    /// measure >= 0.038, except at a real bifurcation (the two-tube robot at 180 deg, pushed
    /// along its axis by gravity and a tip weight, branches at 9.5 g: 0.007 at 10 g). The
    /// singular value falls linearly into a branch point (that robot is flagged from 8.8 to
    /// 10.2 g) and as the square root of the distance into a fold (the same robot with 20 g,
    /// turned toward its snap at 188.8 deg, is flagged for the last 0.02 deg). The inverse
    /// (MeasuredMz) is worse conditioned than the forward solve of the same shape: the
    /// two-tube robot retracted 75 / 50 mm with 50 g measures 0.036 at 150 deg, where an error
    /// of 0.01 N·mm in the measured m_z moves its tip 0.6 mm, and 0.004 at 180 deg (flagged:
    /// 9 mm); elsewhere in the range >= 0.036. 0 turns the check off.
    double singularTolerance = 1e-2;
    /// The validity check (above): a resolved converged solution whose largest bending strain
    /// exceeds its tube's max_strain is BeyondStrain. One pass over the nodes per solve (not
    /// per Newton iteration): about 70 k instructions at 50 steps, +1.3 % on a tracked forward
    /// solve, +1.9 % on a tracked inverse, +0.5 % on a tracked RK45 forward solve (instruction
    /// counts, callgrind; bench_cosserat's tracking rows, last argument 2 without it). false
    /// turns it off (strainRatio stays NaN).
    bool strainCheck = true;
    /// A solve stops with TimedOut once std::chrono::steady_clock passes this time (checked
    /// before every integration, so it stops within one integration). Default: never. Can be
    /// changed on a workspace (CosseratWorkspace::setDeadline) without resizing it.
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

inline constexpr int kMaxCosseratSteps = 100000;

/// A force on the backbone at arc length s (0 < s <= tip), base frame.
struct PointForce {
    double s = 0;                 ///< m
    Vec3 force_B = Vec3::Zero();  ///< N
};

/// The known external loads of a forward solve (own weight comes from the options and robot).
struct TipLoad {
    Vec3 force_B = Vec3::Zero();   ///< N, at the innermost tube's tip
    Vec3 moment_B = Vec3::Zero();  ///< N·m, at the innermost tube's tip
    std::vector<PointForce> pointForces;
};

enum class CosseratStatus {
    Converged,     ///< converged, resolved, well conditioned, within max_strain: a valid solution
    NotConverged,  ///< iterations exhausted or no descent: the shape is not a solution
    /// Converged, but the tip moves more than CosseratOptions::resolutionTolerance when the
    /// steps are halved: the shape is a solution of the discretisation, not of the model.
    Unresolved,
    /// Converged, but the shooting Jacobian at the solution is near-singular (smallest singular
    /// value below CosseratOptions::singularTolerance): snapping or several equilibria, the
    /// solution may not be the robot's.
    NearSingular,
    /// Converged and resolved, but a tube's bending strain exceeds its max_strain
    /// (CosseratSolution::strainRatio > 1): outside the model's validity envelope. Decided
    /// after NearSingular and Unresolved (a solution must be resolved before its strain means
    /// anything).
    BeyondStrain,
    TimedOut,              ///< CosseratOptions::deadline passed before the solve finished
    InvalidConfiguration,  ///< see CosseratSolution::config
    NonFiniteInput,        ///< a load or wrench has NaN or infinity
    InvalidLoad,           ///< a point force outside (0, s_tip] or more than maxPointForces
    TooManySteps,          ///< RK45 needed more than maxAdaptiveSteps
    NonFiniteResult,       ///< the integration produced NaN/inf at every attempt
};

const char* toString(CosseratStatus status);

/// The per-sample status (ctr/status.h) of a Cosserat solve, one mapping for the CLI and the
/// GUI: Converged -> Ok; NotConverged, TooManySteps, TimedOut -> NotConverged; Unresolved ->
/// Unresolved; NearSingular -> NearSingular; BeyondStrain -> BeyondStrain; InvalidConfiguration ->
/// InvalidConfiguration; NonFiniteInput -> NonFiniteWrench; InvalidLoad (a point force off the
/// robot or too many: the load does not fit the robot) -> InvalidConfiguration; NonFiniteResult ->
/// NonFiniteResult.
EstimateStatus toEstimateStatus(CosseratStatus status) noexcept;

/// Result of a solve: the innermost tube's centreline at every integration node, base frame.
/// Arrays are sized once to the workspace's node capacity; the first `count` are valid.
struct CosseratSolution {
    CosseratStatus status = CosseratStatus::NotConverged;
    /// status == Converged; never true for an unconverged, unresolved, near-singular or
    /// beyond-strain solution
    bool converged = false;
    /// Scaled residual norm of the boundary conditions: moment mismatches (N·m) times L / EI_0,
    /// i.e. the bending angle (rad) such a moment error would cause over the robot's length.
    /// TorsionFreeTip: includes the weighted m_z misfit, which need not vanish.
    double residual = std::numeric_limits<double>::infinity();
    /// m: how far the tip moves when the steps are halved (CosseratOptions::resolutionTolerance);
    /// NaN if the check did not run (not converged, or the check is off).
    double resolution = std::numeric_limits<double>::quiet_NaN();
    /// Smallest singular value of the dimensionless shooting Jacobian at the solution
    /// (CosseratOptions::singularTolerance); NaN if not converged or there are no unknowns
    /// (inverse, MeasuredMz, one tube).
    double conditioning = std::numeric_limits<double>::quiet_NaN();
    /// max over nodes and tubes present of eps_i / max_strain_i, eps_i = r_i |u_i - u*_i|
    /// (header, "validity"); > 1 means BeyondStrain. NaN if not computed (not converged or not
    /// resolved). As EstimateResult::strainRatio.
    double strainRatio = std::numeric_limits<double>::quiet_NaN();
    int strainTube = -1;  ///< 0-based tube of that maximum, -1 if not computed
    double strainS = std::numeric_limits<double>::quiet_NaN();  ///< m, arc length of that node
    int iterations = 0;                                         ///< accepted Newton steps
    int integrations = 0;  ///< ODE integrations (Newton's with their variational equations)
    double timeMs = 0;     ///< wall time of the solve
    ConfigCheck config;    ///< the failed check when status is InvalidConfiguration
    int tubesInFront = 0;  ///< tubes that reach in front of the base (the others are left out)

    Wrench base_B;   ///< resultant of all external loads on the robot, about B's origin
    Wrench tip_B;    ///< internal wrench at the tip (inverse: the estimated tip load)
    Pose tipPose_B;  ///< tip position and frame in B
    std::array<double, kMaxTubes> baseTorsion{};  ///< u_iz(0), 1/m
    std::array<double, kMaxTubes> baseAngle{};    ///< psi_i(0) = alpha_i - beta_i u_iz(0), rad
    std::array<double, kMaxTubes> endTorsion{};   ///< u_iz at tube i's distal end, 1/m

    int count = 0;
    std::vector<double> s;     ///< m, arc length of each node
    std::vector<Vec3> p_B;     ///< m, centreline
    std::vector<Mat3> R_B;     ///< backbone frame (z along the centreline), R(0) = I
    std::vector<Vec3> n_B;     ///< N, internal force (proximal side of a point force)
    std::vector<Vec3> m_B;     ///< N·m, internal moment
    std::vector<int> segment;  ///< index into CosseratWorkspace::segments of the step ending here
    /// u_iz(s) per tube, 1/m; NaN beyond tube i's distal end.
    std::vector<std::array<double, kMaxTubes>> torsion;
    /// psi_i(s): angle about z from R_B(s) to tube i's material frame, rad; NaN beyond its end.
    std::vector<std::array<double, kMaxTubes>> angle;

    Pose pose_B(int i) const { return {p_B[i], R_B[i]}; }
};

struct CosseratScratch;  // solver internals (cosserat.cpp)

class CosseratWorkspace {
public:
    /// A CosseratOptions field out of range. what() reads "CosseratOptions.<field>: <reason>".
    class OptionsError : public std::invalid_argument {
    public:
        OptionsError(std::string field, const std::string& reason);
        const std::string& field() const { return m_field; }

    private:
        std::string m_field;
    };

    /// Sizes every buffer for this robot and options. Throws RobotError if the robot breaks the
    /// schema (validateRobot), OptionsError if an option is out of range.
    CosseratWorkspace(const Robot& robot, const CosseratOptions& options = {});
    ~CosseratWorkspace();
    CosseratWorkspace(CosseratWorkspace&&) noexcept;
    CosseratWorkspace& operator=(CosseratWorkspace&&) noexcept;

    const CosseratOptions& options() const { return m_options; }
    int tubeCount() const { return m_tubes; }
    int nodeCapacity() const { return m_capacity; }
    /// Forget the warm starts: the next solves start cold.
    void clearWarmStart();
    /// Sets options().deadline for the next solves (the only option that can change).
    void setDeadline(std::chrono::steady_clock::time_point deadline) {
        m_options.deadline = deadline;
    }

    SegmentList segments;       ///< segments of the last solve
    CosseratSolution solution;  ///< result of the last solve, base frame

private:
    friend struct CosseratAccess;
    CosseratOptions m_options;
    int m_tubes = 0;
    int m_capacity = 0;
    std::unique_ptr<CosseratScratch> m_scratch;
};

/// Forward problem: shape, base wrench (f0, m0 in B, about B's origin: for a tip force F alone
/// f0 = F, m0 = p_tip x F) and torsions for configuration q and known loads (plus own weight if
/// options.gravity). Unknowns m_x(0), m_y(0), u_iz(0) (n(0) is the sum of the loads); Newton
/// with the Jacobian from the variational equations and a backtracking line search, warm
/// started from the workspace's last converged forward solution (options.warmStart), then
/// checked for resolution and conditioning (the statuses above). Never throws; returns
/// ws.solution.
const CosseratSolution& solveForward(const Robot& robot, const Configuration& q,
                                     const TipLoad& load, CosseratWorkspace& ws) noexcept;

/// Inverse problem (the "cosserat" estimator): shape and tip load from a measured base wrench
/// w_B (resultant of all external loads, own weight included, in B, about B's origin), assuming
/// the only unknown load acts at the tip. Unknowns are the base torsions, handled as
/// options.inverseTorsion says. Never throws; returns ws.solution.
const CosseratSolution& solveInverse(const Robot& robot, const Configuration& q, const Wrench& w_B,
                                     CosseratWorkspace& ws) noexcept;

/// Resamples the centreline of a solution every `spacing` metres from the base (s = 0, spacing,
/// 2 spacing, ..., and the tip) into `out` (base frame): positions by cubic Hermite
/// interpolation of the nodes' positions and tangents R e_z (error O(h^4) in the node spacing
/// h), frames by geodesic interpolation. Grows out's arrays only if they are too small. Returns
/// the number of samples, 0 if the solution is empty, spacing <= 0 or not finite, or the
/// samples would number more than 2^30 (a caller bounds the count first: cli simulate).
int resampleCentreline(const CosseratSolution& solution, double spacing, Backbone& out);

/// The forward shooting residual r(x) (scaled like CosseratSolution::residual) and its Jacobian
/// dr/dx from the variational equations, at base unknowns x = (m_x(0), m_y(0) in N·m;
/// u_1z(0), ..., u_nz(0) in 1/m) for the n = tubesInFront tubes. Rows: the tip moment's x and y
/// in the tip frame, tube 1's torsional tip moment, then G_i J_i u_iz at tube i's end, i > 1.
/// For tests (variational Jacobian vs finite differences) and diagnostics; it allocates r and J.
/// Overwrites ws.solution's nodes. Returns false if the input is invalid or the result is not
/// finite.
bool evaluateForwardShooting(const Robot& robot, const Configuration& q, const TipLoad& load,
                             const Eigen::VectorXd& x, CosseratWorkspace& ws, Eigen::VectorXd& r,
                             Eigen::MatrixXd& J);

}  // namespace ctr
