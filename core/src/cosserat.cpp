#include "ctr/cosserat.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "ctr/detail/sincos.h"

namespace ctr {

// ------------------------------------------------------------------------------------------------
// State layout. One flat array holds the base state and, behind it, K tangent directions of the
// variational equations (one per shooting unknown), so a single Runge-Kutta step advances both
// and the Jacobian is the exact derivative of the discrete map (quadratic Newton convergence).
//   base:    p (3) | R (9, column-major) | n (3) | m (3) | psi_i (nf) | u_iz (nf)
//   tangent: w (3) | dm (3) | dpsi_i (nf) | du_iz (nf), each component for all K directions
//            side by side (component j of direction k at base + j K + k), so that the
//            variational equations are loops over k the compiler vectorises.
// The frame's tangent is stored as dR = R [w]x (3 numbers instead of 9). n(0) is known in every
// problem (the sum of the loads, or the measured force), so dn = 0 and is not stored; p feeds
// nothing back, so dp is not stored either.
// ------------------------------------------------------------------------------------------------
namespace {

constexpr int kMaxDirections = kMaxTubes + 2;  // forward: m_x, m_y, u_1z .. u_Nz
constexpr int kMaxRows = kMaxTubes + 2;        // forward: K rows; least squares: N + 1
constexpr int kBaseMax = 18 + 2 * kMaxTubes;
constexpr int kMaxState = kBaseMax + kMaxDirections * (6 + 2 * kMaxTubes);
constexpr int kP = 0, kR = 3, kN = 12, kM = 15, kPsi = 18;

using MatJ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxDirections>;
using VecR = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
using VecX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDirections, 1>;

struct Layout {
    int nf = 0;       // tubes in front of the base (states present)
    int K = 0;        // tangent directions integrated
    int base = 0;     // 18 + 2 nf
    int dirSize = 0;  // 6 + 2 nf
    int size = 0;     // base + K dirSize
    int uz() const { return kPsi + nf; }
    int tan(int j, int k) const { return base + j * K + k; }  // tangent component j, direction k
};

Layout makeLayout(int nf, int K) {
    Layout L;
    L.nf = nf;
    L.K = K;
    L.base = 18 + 2 * nf;
    L.dirSize = 6 + 2 * nf;
    L.size = L.base + K * L.dirSize;
    return L;
}

}  // namespace

// Types of CosseratScratch (which the header names, so they cannot be in the anonymous
// namespace); a namespace of their own keeps them from colliding with other files' types.
namespace cosserat_internal {

/// Per segment: the constants of the right-hand side.
struct SegCoeff {
    int tubes = 0;                          // tubes present: 0 .. tubes-1 (always contiguous)
    double invEI = 0;                       // 1 / sum E_i I_i
    Vec3 f_B = Vec3::Zero();                // distributed force sum rho_i A_i g_B, N/m (scaled)
    Vec3 fFull = Vec3::Zero();              // the same at full load (continuation scales f_B)
    std::array<double, kMaxTubes> eiK{};    // E_i I_i kappa_i on a curved part, 0 on a straight one
    std::array<double, kMaxTubes> rK{};     // eiK_i / (G_i J_i)
    std::array<double, kMaxTubes> kappa{};  // kappa_i on a curved part, 0 on a straight one
};

/// An integration interval between consecutive break points (segment ends and point forces).
struct Interval {
    double s0 = 0, s1 = 0;
    int seg = 0;
    int tubesAfter = 0;        // tubes present after s1: those in [tubesAfter, tubes) end at s1
    Vec3 jump = Vec3::Zero();  // sum of the point forces at s1 (scaled)
    Vec3 jumpFull = Vec3::Zero();
};

}  // namespace cosserat_internal

using cosserat_internal::Interval;
using cosserat_internal::SegCoeff;

struct CosseratScratch {
    std::array<SegCoeff, kMaxSegments> coeff{};
    std::vector<Interval> intervals;  // capacity kMaxSegments + maxPointForces
    int intervalCount = 0;
    std::vector<PointForce> forces;  // sorted copy of the point forces
    // RK45: the mesh of the last adaptive integration, replayed while Newton iterates.
    std::vector<double> meshS;
    std::vector<int> meshIntervalEnd;  // node index of each interval's end
    // Torsion at each tube's distal end and its derivatives along the tangent directions.
    std::array<double, kMaxTubes> endUz{};
    std::array<std::array<double, kMaxDirections>, kMaxTubes> endDuz{};
    double hLast = 0;  // RK45 step carried from one integration to the next
    // Runge-Kutta stage buffers, kept here so that a step neither allocates nor clears them.
    enum Buffer { K1, K2, K3, K4, K5, K6, K7, Yt, Y5, Y, BufferCount };
    std::array<std::array<double, kMaxState>, BufferCount> buf{};
    double* b(Buffer i) { return buf[i].data(); }
    // Warm starts: last converged unknowns per problem.
    std::array<double, kMaxDirections> forwardX{};
    int forwardN = -1;
    std::array<double, kMaxDirections> inverseX{};
    int inverseN = -1;
    InverseTorsion inverseMode = InverseTorsion::MeasuredMz;
};

struct CosseratAccess {
    static CosseratScratch& scratch(CosseratWorkspace& ws) { return *ws.m_scratch; }
};

const char* toString(CosseratStatus status) {
    switch (status) {
        case CosseratStatus::Converged:
            return "converged";
        case CosseratStatus::NotConverged:
            return "shooting did not converge";
        case CosseratStatus::Unresolved:
            return "converged, but the tip moves more than resolutionTolerance when the steps "
                   "are halved";
        case CosseratStatus::NearSingular:
            return "converged, but the shooting Jacobian is near-singular (snapping, several "
                   "equilibria)";
        case CosseratStatus::BeyondStrain:
            return "converged and resolved, but a tube's bending strain exceeds its max_strain";
        case CosseratStatus::TimedOut:
            return "stopped at the deadline";
        case CosseratStatus::InvalidConfiguration:
            return "invalid tube configuration";
        case CosseratStatus::NonFiniteInput:
            return "load or wrench is not finite (NaN or infinity)";
        case CosseratStatus::InvalidLoad:
            return "point force outside the robot or too many point forces";
        case CosseratStatus::TooManySteps:
            return "adaptive integration needed more than maxAdaptiveSteps steps";
        case CosseratStatus::NonFiniteResult:
            return "integration is not finite (absurd load?)";
    }
    return "unknown";
}

EstimateStatus toEstimateStatus(CosseratStatus status) noexcept {
    switch (status) {
        case CosseratStatus::Converged:
            return EstimateStatus::Ok;
        case CosseratStatus::NotConverged:
        case CosseratStatus::TooManySteps:
        case CosseratStatus::TimedOut:
            return EstimateStatus::NotConverged;
        case CosseratStatus::Unresolved:
            return EstimateStatus::Unresolved;
        case CosseratStatus::NearSingular:
            return EstimateStatus::NearSingular;
        case CosseratStatus::BeyondStrain:
            return EstimateStatus::BeyondStrain;
        case CosseratStatus::InvalidConfiguration:
        case CosseratStatus::InvalidLoad:  // the load does not fit the robot
            return EstimateStatus::InvalidConfiguration;
        case CosseratStatus::NonFiniteInput:
            return EstimateStatus::NonFiniteWrench;
        case CosseratStatus::NonFiniteResult:
            return EstimateStatus::NonFiniteResult;
    }
    return EstimateStatus::NotConverged;
}

// ------------------------------------------------------------------------------------------------
// Workspace
// ------------------------------------------------------------------------------------------------

CosseratWorkspace::OptionsError::OptionsError(std::string field, const std::string& reason)
    : std::invalid_argument("CosseratOptions." + field + ": " + reason),
      m_field(std::move(field)) {}

namespace {

void checkOptions(const CosseratOptions& o) {
    using Error = CosseratWorkspace::OptionsError;
    auto positiveFinite = [](const char* field, double v) {
        if (!(std::isfinite(v) && v > 0.0))
            throw Error(field, "must be finite and > 0, got " + std::to_string(v));
    };
    if (o.stepsPerSegment < 1 || o.stepsPerSegment > kMaxCosseratSteps)
        throw Error("stepsPerSegment", "must be in 1.." + std::to_string(kMaxCosseratSteps) +
                                           ", got " + std::to_string(o.stepsPerSegment));
    positiveFinite("relTolerance", o.relTolerance);
    positiveFinite("absTolerance", o.absTolerance);
    if (o.maxAdaptiveSteps < 1 || o.maxAdaptiveSteps > 10 * kMaxCosseratSteps)
        throw Error("maxAdaptiveSteps", "must be in 1.." + std::to_string(10 * kMaxCosseratSteps) +
                                            ", got " + std::to_string(o.maxAdaptiveSteps));
    if (o.maxIterations < 1)
        throw Error("maxIterations", "must be >= 1, got " + std::to_string(o.maxIterations));
    positiveFinite("residualTolerance", o.residualTolerance);
    if (o.maxPointForces < 0 || o.maxPointForces > 1000)
        throw Error("maxPointForces",
                    "must be in 0..1000, got " + std::to_string(o.maxPointForces));
    positiveFinite("mzWeight", o.mzWeight);
    if (!(o.resolutionTolerance > 0.0))  // +infinity: check off
        throw Error("resolutionTolerance", "must be > 0 (infinity: no check), got " +
                                               std::to_string(o.resolutionTolerance));
    if (!(o.singularTolerance >= 0.0 && std::isfinite(o.singularTolerance)))
        throw Error("singularTolerance", "must be finite and >= 0 (0: no check), got " +
                                             std::to_string(o.singularTolerance));
}

}  // namespace

CosseratWorkspace::CosseratWorkspace(const Robot& robot, const CosseratOptions& options)
    : m_options(options), m_scratch(std::make_unique<CosseratScratch>()) {
    validateRobot(robot, robot.name.empty() ? "robot" : robot.name);
    checkOptions(options);
    m_tubes = robot.tubeCount();
    const int maxIntervals = 2 * m_tubes + options.maxPointForces;
    if (options.integrator == Integrator::Rk4)
        m_capacity = maxIntervals * options.stepsPerSegment + 1;
    else
        m_capacity = options.maxAdaptiveSteps + 1;
    CosseratSolution& s = solution;
    const auto n = static_cast<std::size_t>(m_capacity);
    s.s.resize(n);
    s.p_B.resize(n);
    s.R_B.resize(n);
    s.n_B.resize(n);
    s.m_B.resize(n);
    s.segment.resize(n);
    s.torsion.resize(n);
    s.angle.resize(n);
    CosseratScratch& S = *m_scratch;
    S.intervals.resize(static_cast<std::size_t>(maxIntervals));
    S.forces.resize(static_cast<std::size_t>(options.maxPointForces));
    if (options.integrator == Integrator::Rk45) {
        S.meshS.resize(n);
        S.meshIntervalEnd.resize(static_cast<std::size_t>(maxIntervals));
    }
}

CosseratWorkspace::~CosseratWorkspace() = default;
CosseratWorkspace::CosseratWorkspace(CosseratWorkspace&&) noexcept = default;
CosseratWorkspace& CosseratWorkspace::operator=(CosseratWorkspace&&) noexcept = default;

void CosseratWorkspace::clearWarmStart() {
    m_scratch->forwardN = -1;
    m_scratch->inverseN = -1;
}

// ------------------------------------------------------------------------------------------------
// Right-hand side: the model equations of the header, and their variational equations.
// ------------------------------------------------------------------------------------------------
namespace {

/// sin and cos of a tube angle of any size: Cody-Waite reduction by pi/2 (fdlibm's two-part
/// pi/2: the product k * pio2Hi is exact for |k| < 2^20) onto |r| <= pi/4, where
/// detail::sinCos is exact to about one ulp, then the quadrant. The angles psi_i are rarely
/// below pi/4, and libm's sin and cos would otherwise cost more than the rest of a step.
inline void sinCosAny(double x, double& s, double& c) noexcept {
    constexpr double twoOverPi = 0.63661977236758134308;
    constexpr double pio2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
    constexpr double pio2Lo = 6.07710050650619224932e-11;  // pi/2 - pio2Hi
    if (!(std::abs(x) < 1e5)) {
        s = std::sin(x);
        c = std::cos(x);
        return;
    }
    const double k = std::floor(x * twoOverPi + 0.5);  // round to nearest (ties up: harmless)
    const double r = (x - k * pio2Hi) - k * pio2Lo;
    double sr, cr;
    detail::sinCos(r, sr, cr);
    switch (static_cast<long>(k) & 3) {
        case 0:
            s = sr;
            c = cr;
            break;
        case 1:
            s = cr;
            c = -sr;
            break;
        case 2:
            s = -sr;
            c = -cr;
            break;
        default:
            s = -cr;
            c = sr;
            break;
    }
}

// Flattened: GCC otherwise keeps sinCos and small Eigen loops out of line (15 % of the time).
[[gnu::flatten]] void rhs(const SegCoeff& c, const Layout& L, const double* y,
                          double* dy) noexcept {
    const int nf = L.nf;
    const Eigen::Map<const Mat3> R(y + kR);
    const Eigen::Map<const Vec3> n(y + kN), m(y + kM);
    const double* psi = y + kPsi;
    const double* uz = y + L.uz();
    const Vec3 c0 = R.col(0), c1 = R.col(1), c2 = R.col(2);

    // Bending shared by all tubes: (R^T m)_xy = sum E_i I_i (u_xy - Rot_z(psi_i) u*_i).
    const Vec3 ml = R.transpose() * m;
    std::array<double, kMaxTubes> cs{}, sn{};
    double bx = ml.x(), by = ml.y();
    for (int i = 0; i < c.tubes; ++i) {
        sinCosAny(psi[i], sn[i], cs[i]);
        bx -= c.eiK[i] * sn[i];  // Rot_z(psi) (0, kappa) = kappa (-sin psi, cos psi)
        by += c.eiK[i] * cs[i];
    }
    const Vec3 u(bx * c.invEI, by * c.invEI, uz[0]);

    Eigen::Map<Vec3>(dy + kP) = c2;
    // R' = R [u]x, column by column: R (u x e_j).
    Eigen::Map<Vec3>(dy + kR) = u.z() * c1 - u.y() * c2;
    Eigen::Map<Vec3>(dy + kR + 3) = u.x() * c2 - u.z() * c0;
    Eigen::Map<Vec3>(dy + kR + 6) = u.y() * c0 - u.x() * c1;
    Eigen::Map<Vec3>(dy + kN) = -c.f_B;
    Eigen::Map<Vec3>(dy + kM) = n.cross(c2);  // m' = -p' x n
    double* dpsi = dy + kPsi;
    double* duz = dy + L.uz();
    for (int i = 0; i < c.tubes; ++i) {
        dpsi[i] = uz[i] - uz[0];
        // u_ix u*_iy - u_iy u*_ix with u_i = Rot_z(psi_i)^T u: kappa (u_x cos psi + u_y sin psi).
        duz[i] = c.rK[i] * (u.x() * cs[i] + u.y() * sn[i]);
    }
    for (int i = c.tubes; i < nf; ++i) dpsi[i] = duz[i] = 0.0;  // beyond the tube's end

    const int K = L.K;
    if (K == 0) return;
    const double* t = y + L.base;
    double* dt = dy + L.base;
    const double* wx = t;
    const double* wy = t + K;
    const double* wz = t + 2 * K;
    const double* dmx = t + 3 * K;
    const double* dmy = t + 4 * K;
    const double* dmz = t + 5 * K;
    const double* duz0 = t + (6 + nf) * K;
    // d(R^T m) = R^T dm - w x (R^T m), since dR = R [w]x; its xy part gives du_xy.
    std::array<double, kMaxDirections> dux{}, duy{};
    for (int k = 0; k < K; ++k) {
        const double ex =
            c0.x() * dmx[k] + c0.y() * dmy[k] + c0.z() * dmz[k] - (wy[k] * ml.z() - wz[k] * ml.y());
        const double ey =
            c1.x() * dmx[k] + c1.y() * dmy[k] + c1.z() * dmz[k] - (wz[k] * ml.x() - wx[k] * ml.z());
        dux[k] = ex * c.invEI;
        duy[k] = ey * c.invEI;
    }
    for (int i = 0; i < c.tubes; ++i) {
        const double* dps = t + (6 + i) * K;
        const double a = c.eiK[i] * cs[i] * c.invEI, b = c.eiK[i] * sn[i] * c.invEI;
        for (int k = 0; k < K; ++k) {
            dux[k] -= a * dps[k];
            duy[k] -= b * dps[k];
        }
    }
    for (int k = 0; k < K; ++k) {
        // (R [w]x)' = R [u]x [w]x + R [w']x must equal d(R [u]x) = R [w]x [u]x + R [du]x:
        // w' = du - u x w.
        dt[k] = dux[k] - (u.y() * wz[k] - u.z() * wy[k]);
        dt[K + k] = duy[k] - (u.z() * wx[k] - u.x() * wz[k]);
        dt[2 * K + k] = duz0[k] - (u.x() * wy[k] - u.y() * wx[k]);
        // d(m') = -d(R e_z) x n with d(R e_z) = R (w x e_z) = w_y c0 - w_x c1.
        const double vx = wy[k] * c0.x() - wx[k] * c1.x();
        const double vy = wy[k] * c0.y() - wx[k] * c1.y();
        const double vz = wy[k] * c0.z() - wx[k] * c1.z();
        dt[3 * K + k] = n.y() * vz - n.z() * vy;
        dt[4 * K + k] = n.z() * vx - n.x() * vz;
        dt[5 * K + k] = n.x() * vy - n.y() * vx;
    }
    for (int i = 0; i < c.tubes; ++i) {
        const double* dps = t + (6 + i) * K;
        const double* duzi = t + (6 + nf + i) * K;
        double* ddps = dt + (6 + i) * K;
        double* dduz = dt + (6 + nf + i) * K;
        const double rc = c.rK[i] * cs[i], rs = c.rK[i] * sn[i];
        const double rp = c.rK[i] * (u.y() * cs[i] - u.x() * sn[i]);
        for (int k = 0; k < K; ++k) {
            ddps[k] = duzi[k] - duz0[k];
            dduz[k] = rc * dux[k] + rs * duy[k] + rp * dps[k];
        }
    }
    for (int i = c.tubes; i < nf; ++i) {
        std::fill(dt + (6 + i) * K, dt + (7 + i) * K, 0.0);
        std::fill(dt + (6 + nf + i) * K, dt + (7 + nf + i) * K, 0.0);
    }
}

// ------------------------------------------------------------------------------------------------
// Problems: which unknowns, how they build the base state, which rows they are solved against.
// ------------------------------------------------------------------------------------------------

enum class Kind { Forward, InverseMz, InverseLs };

struct Problem {
    Kind kind = Kind::Forward;
    Layout L;  // with K = number of unknowns
    int rows = 0;
    Vec3 n0 = Vec3::Zero();  // n(0): sum of the loads (forward) or the measured force
    Vec3 m0 = Vec3::Zero();  // inverse: measured base moment
    Vec3 tipMoment = Vec3::Zero();
    double scale = 1;         // residual scale L / EI_0, 1/(N·m)
    double lengthRef = 1;     // tip arc length, m
    double stiffnessRef = 1;  // EI_0, N·m^2
    double mzWeight = 1;
    std::array<double, kMaxTubes> GJ{}, alpha{}, beta{};
    std::array<double, kMaxTubes> rOverMax{};  // r_i / max_strain_i (outer radius), m
};

/// Base state y(0) and its tangents from the unknowns x (see the header's parameterisation).
void initialState(const Problem& P, const Layout& L, const double* x, double* y) {
    std::fill(y, y + L.size, 0.0);
    const int nf = L.nf;
    y[kR + 0] = y[kR + 4] = y[kR + 8] = 1.0;  // R(0) = I
    Eigen::Map<Vec3>(y + kN) = P.n0;
    double* psi = y + kPsi;
    double* uz = y + L.uz();
    Vec3 m = P.m0;
    switch (P.kind) {
        case Kind::Forward:
            for (int i = 0; i < nf; ++i) uz[i] = x[2 + i];
            m.x() = x[0];
            m.y() = x[1];
            break;
        case Kind::InverseMz: {
            double rest = P.m0.z();
            for (int i = 1; i < nf; ++i) {
                uz[i] = x[i - 1];
                rest -= P.GJ[i] * uz[i];
            }
            uz[0] = rest / P.GJ[0];  // the measured m_z fixes the sum of the torsional moments
            break;
        }
        case Kind::InverseLs:
            for (int i = 0; i < nf; ++i) uz[i] = x[i];
            break;
    }
    if (P.kind != Kind::InverseMz) {
        m.z() = 0.0;
        for (int i = 0; i < nf; ++i) m.z() += P.GJ[i] * uz[i];
    }
    Eigen::Map<Vec3>(y + kM) = m;
    // The part behind the base only twists: psi_i(0) = alpha_i - beta_i u_iz(0).
    for (int i = 0; i < nf; ++i) psi[i] = P.alpha[i] - P.beta[i] * uz[i];

    // Tangents: component j of direction k at L.tan(j, k); dm at j = 3..5, dpsi_i at 6 + i,
    // du_iz at 6 + nf + i.
    auto dm = [&](int a, int k) -> double& { return y[L.tan(3 + a, k)]; };
    auto dpsi = [&](int i, int k) -> double& { return y[L.tan(6 + i, k)]; };
    auto duz = [&](int i, int k) -> double& { return y[L.tan(6 + nf + i, k)]; };
    for (int k = 0; k < L.K; ++k) {
        switch (P.kind) {
            case Kind::Forward:
                if (k < 2) {
                    dm(k, k) = 1.0;
                } else {
                    const int i = k - 2;
                    dm(2, k) = P.GJ[i];
                    duz(i, k) = 1.0;
                    dpsi(i, k) = -P.beta[i];
                }
                break;
            case Kind::InverseMz: {
                const int i = k + 1;
                duz(i, k) = 1.0;
                dpsi(i, k) = -P.beta[i];
                duz(0, k) = -P.GJ[i] / P.GJ[0];
                dpsi(0, k) = -P.beta[0] * duz(0, k);
                break;
            }
            case Kind::InverseLs:
                dm(2, k) = P.GJ[k];
                duz(k, k) = 1.0;
                dpsi(k, k) = -P.beta[k];
                break;
        }
    }
}

/// Boundary-condition residual (scaled) and its Jacobian from the state at the tip.
void residual(const Problem& P, const Layout& L, const double* x, const double* y,
              const CosseratScratch& S, bool wantJ, VecR& r, MatJ& J) {
    const int nf = L.nf;
    const int K = P.L.K;
    r.resize(P.rows);
    if (wantJ) J.resize(P.rows, K);
    switch (P.kind) {
        case Kind::Forward: {
            const Eigen::Map<const Mat3> R(y + kR);
            const Eigen::Map<const Vec3> m(y + kM);
            const Vec3 a = R.transpose() * (m - P.tipMoment);  // tip moment mismatch, tip frame
            const Vec3 b = R.transpose() * P.tipMoment;
            r(0) = a.x();
            r(1) = a.y();
            // The torsional part is carried by tube 1's torsion (the only tube at the tip).
            r(2) = P.GJ[0] * S.endUz[0] - b.z();
            for (int i = 1; i < nf; ++i) r(2 + i) = P.GJ[i] * S.endUz[i];
            if (wantJ) {
                for (int k = 0; k < K; ++k) {
                    const Vec3 w(y[L.tan(0, k)], y[L.tan(1, k)], y[L.tan(2, k)]);
                    const Vec3 dm(y[L.tan(3, k)], y[L.tan(4, k)], y[L.tan(5, k)]);
                    const Vec3 da = R.transpose() * dm - w.cross(a);
                    J(0, k) = da.x();
                    J(1, k) = da.y();
                    J(2, k) = P.GJ[0] * S.endDuz[0][k] + w.cross(b).z();
                    for (int i = 1; i < nf; ++i) J(2 + i, k) = P.GJ[i] * S.endDuz[i][k];
                }
            }
            break;
        }
        case Kind::InverseMz:
            for (int i = 1; i < nf; ++i) {
                r(i - 1) = P.GJ[i] * S.endUz[i];
                if (wantJ)
                    for (int k = 0; k < K; ++k) J(i - 1, k) = P.GJ[i] * S.endDuz[i][k];
            }
            break;
        case Kind::InverseLs: {
            double mz = 0.0;
            for (int i = 0; i < nf; ++i) {
                r(i) = P.GJ[i] * S.endUz[i];
                mz += P.GJ[i] * x[i];
                if (wantJ)
                    for (int k = 0; k < K; ++k) J(i, k) = P.GJ[i] * S.endDuz[i][k];
            }
            r(nf) = P.mzWeight * (mz - P.m0.z());
            if (wantJ)
                for (int k = 0; k < K; ++k) J(nf, k) = P.mzWeight * P.GJ[k];
            break;
        }
    }
    r *= P.scale;
    if (wantJ) J *= P.scale;
}

// ------------------------------------------------------------------------------------------------
// Integration
// ------------------------------------------------------------------------------------------------

enum class Mesh { Fixed, Adapt, Replay };

struct Integration {
    const Problem& P;
    const Layout& L;
    const CosseratOptions& o;
    CosseratScratch& S;
    CosseratSolution& sol;
    int nodes = 0;  // nodes written
    // The resolution check: every step split into `refine` steps, and neither nodes nor the
    // tubes' end torsions written (the solution's stay those of the reported mesh).
    int refine = 1;
    bool recordNodes = true;

    void record(int j, double s, int seg, const double* y, int tubesHere) {
        if (!recordNodes) return;
        sol.s[j] = s;
        sol.p_B[j] = Eigen::Map<const Vec3>(y + kP);
        sol.R_B[j] = Eigen::Map<const Mat3>(y + kR);
        sol.n_B[j] = Eigen::Map<const Vec3>(y + kN);
        sol.m_B[j] = Eigen::Map<const Vec3>(y + kM);
        sol.segment[j] = seg;
        auto& tor = sol.torsion[j];
        auto& ang = sol.angle[j];
        constexpr double nan = std::numeric_limits<double>::quiet_NaN();
        tor.fill(nan);
        ang.fill(nan);
        for (int i = 0; i < tubesHere; ++i) {
            tor[i] = y[L.uz() + i];
            ang[i] = y[kPsi + i];
        }
    }

    /// At an interval's end: note the torsion of the tubes that end there, apply point forces.
    void endInterval(const Interval& iv, double* y) {
        const SegCoeff& c = S.coeff[iv.seg];
        for (int i = iv.tubesAfter; recordNodes && i < c.tubes; ++i) {
            S.endUz[i] = y[L.uz() + i];
            for (int k = 0; k < L.K; ++k) S.endDuz[i][k] = y[L.tan(6 + L.nf + i, k)];
        }
        Eigen::Map<Vec3>(y + kN) -= iv.jump;  // n(s+) = n(s-) - F_k; dn stays 0
    }

    void rk4Step(const SegCoeff& c, double* y, double h) {
        double* k1 = S.b(S.K1);
        double* k2 = S.b(S.K2);
        double* k3 = S.b(S.K3);
        double* k4 = S.b(S.K4);
        double* yt = S.b(S.Yt);
        const int n = L.size;
        rhs(c, L, y, k1);
        for (int i = 0; i < n; ++i) yt[i] = y[i] + 0.5 * h * k1[i];
        rhs(c, L, yt, k2);
        for (int i = 0; i < n; ++i) yt[i] = y[i] + 0.5 * h * k2[i];
        rhs(c, L, yt, k3);
        for (int i = 0; i < n; ++i) yt[i] = y[i] + h * k3[i];
        rhs(c, L, yt, k4);
        const double h6 = h / 6.0;
        for (int i = 0; i < n; ++i) y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }

    CosseratStatus fixed(double* y) {
        int j = 0;
        record(0, 0.0, 0, y, S.coeff[0].tubes);
        const int steps = o.stepsPerSegment * refine;
        for (int v = 0; v < S.intervalCount; ++v) {
            const Interval& iv = S.intervals[v];
            const SegCoeff& c = S.coeff[iv.seg];
            const double h = (iv.s1 - iv.s0) / steps;
            for (int k = 0; k < steps; ++k) {
                rk4Step(c, y, h);
                ++j;
                record(j, k + 1 == steps ? iv.s1 : iv.s0 + (k + 1) * h, iv.seg, y, c.tubes);
            }
            endInterval(iv, y);
        }
        nodes = j + 1;
        return CosseratStatus::Converged;
    }

    // Dormand-Prince 5(4) (Dormand & Prince 1980), used in local extrapolation mode.
    static constexpr double a21 = 1.0 / 5;
    static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
    static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                            a54 = -212.0 / 729;
    static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                            a64 = 49.0 / 176, a65 = -5103.0 / 18656;
    static constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192,
                            b5 = -2187.0 / 6784, b6 = 11.0 / 84;
    static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                            e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;

    /// One DP5 step from y (k1 = f(y) given) into y5; if err is non-null, also the scaled error
    /// norm (needs k7 = f(y5), returned in k7 for FSAL).
    void dpStep(const SegCoeff& c, const double* y, const double* k1, double h, double* y5,
                double* k7, double* err) {
        double* k2 = S.b(S.K2);
        double* k3 = S.b(S.K3);
        double* k4 = S.b(S.K4);
        double* k5 = S.b(S.K5);
        double* k6 = S.b(S.K6);
        double* yt = S.b(S.Yt);
        const int n = L.size;
        for (int i = 0; i < n; ++i) yt[i] = y[i] + h * a21 * k1[i];
        rhs(c, L, yt, k2);
        for (int i = 0; i < n; ++i) yt[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
        rhs(c, L, yt, k3);
        for (int i = 0; i < n; ++i) yt[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        rhs(c, L, yt, k4);
        for (int i = 0; i < n; ++i)
            yt[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        rhs(c, L, yt, k5);
        for (int i = 0; i < n; ++i)
            yt[i] =
                y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
        rhs(c, L, yt, k6);
        for (int i = 0; i < n; ++i)
            y5[i] = y[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
        if (!err) return;
        rhs(c, L, y5, k7);
        // Error on the scaled geometric state (header: p / L, R, m L / EI_0, psi, u_z L); n is
        // integrated exactly (n' is constant), the tangents follow the state's mesh.
        const double sp = 1.0 / P.lengthRef, sm = P.lengthRef / P.stiffnessRef, su = P.lengthRef;
        double e = 0.0;
        auto acc = [&](int i, double scale) {
            const double d =
                h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
            const double tol =
                o.absTolerance + o.relTolerance * std::max(std::abs(y[i]), std::abs(y5[i])) * scale;
            e = std::max(e, std::abs(d) * scale / tol);
        };
        for (int i = kP; i < kP + 3; ++i) acc(i, sp);
        for (int i = kR; i < kR + 9; ++i) acc(i, 1.0);
        for (int i = kM; i < kM + 3; ++i) acc(i, sm);
        for (int i = kPsi; i < kPsi + L.nf; ++i) acc(i, 1.0);
        for (int i = L.uz(); i < L.uz() + L.nf; ++i) acc(i, su);
        *err = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
    }

    CosseratStatus adaptive(double* y) {
        double* k1 = S.b(S.K1);
        double* k7 = S.b(S.K7);
        double* y5 = S.b(S.Y5);
        const int capacity = static_cast<int>(sol.s.size());
        int j = 0;
        record(0, 0.0, 0, y, S.coeff[0].tubes);
        S.meshS[0] = 0.0;
        double h = S.hLast > 0.0 ? S.hLast : 0.01 * P.lengthRef;
        const double hMin = 1e-12 * P.lengthRef;
        for (int v = 0; v < S.intervalCount; ++v) {
            const Interval& iv = S.intervals[v];
            const SegCoeff& c = S.coeff[iv.seg];
            double s = iv.s0;
            rhs(c, L, y, k1);
            while (s < iv.s1) {
                const bool last = s + h >= iv.s1 - 1e-12 * P.lengthRef;
                const double hs = last ? iv.s1 - s : h;
                double err = 0.0;
                dpStep(c, y, k1, hs, y5, k7, &err);
                // Step-size control with safety 0.9 and growth bounded to [0.2, 5] per step.
                const double fac =
                    err > 0.0 ? std::clamp(0.9 * std::pow(err, -0.2), 0.2, 5.0) : 5.0;
                if (err <= 1.0) {
                    if (j + 1 >= capacity) return CosseratStatus::TooManySteps;
                    std::copy(y5, y5 + L.size, y);
                    std::copy(k7, k7 + L.size, k1);  // FSAL
                    s = last ? iv.s1 : s + hs;
                    ++j;
                    S.meshS[j] = s;
                    record(j, s, iv.seg, y, c.tubes);
                    if (!last || fac < 1.0) h = hs * fac;
                } else {
                    if (!std::isfinite(err)) return CosseratStatus::NonFiniteResult;
                    h = hs * std::min(fac, 1.0);
                    if (h < hMin) return CosseratStatus::TooManySteps;
                }
            }
            S.meshIntervalEnd[v] = j;
            endInterval(iv, y);
        }
        S.hLast = h;
        nodes = j + 1;
        return CosseratStatus::Converged;
    }

    CosseratStatus replay(double* y) {
        double* k1 = S.b(S.K1);
        double* y5 = S.b(S.Y5);
        int j = 0;
        record(0, 0.0, 0, y, S.coeff[0].tubes);
        for (int v = 0; v < S.intervalCount; ++v) {
            const Interval& iv = S.intervals[v];
            const SegCoeff& c = S.coeff[iv.seg];
            for (; j < S.meshIntervalEnd[v];) {
                const double h = (S.meshS[j + 1] - S.meshS[j]) / refine;
                for (int sub = 0; sub < refine; ++sub) {
                    rhs(c, L, y, k1);
                    dpStep(c, y, k1, h, y5, nullptr, nullptr);
                    std::copy(y5, y5 + L.size, y);
                }
                ++j;
                record(j, S.meshS[j], iv.seg, y, c.tubes);
            }
            endInterval(iv, y);
        }
        nodes = j + 1;
        return CosseratStatus::Converged;
    }
};

using Clock = std::chrono::steady_clock;

bool pastDeadline(const CosseratOptions& o) {
    return o.deadline != Clock::time_point::max() && Clock::now() >= o.deadline;
}

/// Integrates from the unknowns x to the tip; writes the nodes into sol and the residual r (and
/// Jacobian J if wantJ). Returns Converged on success (the word for "ok" here), TimedOut without
/// integrating once the deadline has passed.
CosseratStatus evaluate(const Problem& P, const double* x, Mesh mesh, bool wantJ,
                        const CosseratOptions& o, CosseratScratch& S, CosseratSolution& sol,
                        VecR& r, MatJ& J) {
    if (pastDeadline(o)) return CosseratStatus::TimedOut;
    const Layout L = makeLayout(P.L.nf, wantJ ? P.L.K : 0);
    double* y = S.b(S.Y);
    initialState(P, L, x, y);
    Integration integ{P, L, o, S, sol};
    CosseratStatus st;
    switch (mesh) {
        case Mesh::Fixed:
            st = integ.fixed(y);
            break;
        case Mesh::Adapt:
            st = integ.adaptive(y);
            break;
        default:
            st = integ.replay(y);
            break;
    }
    ++sol.integrations;
    sol.count = 0;
    if (st != CosseratStatus::Converged) return st;
    for (int i = 0; i < L.size; ++i)
        if (!std::isfinite(y[i])) return CosseratStatus::NonFiniteResult;
    residual(P, L, x, y, S, wantJ, r, J);
    if (!r.allFinite() || (wantJ && !J.allFinite())) return CosseratStatus::NonFiniteResult;
    sol.count = integ.nodes;
    return CosseratStatus::Converged;
}

/// The resolution check's integration: from the unknowns x with every step of the last mesh
/// (RK4's fixed one, or RK45's adapted one) split in two, without variational equations and
/// without touching the solution's nodes. Writes the tip position into tip_B.
CosseratStatus refinedTip(const Problem& P, const double* x, const CosseratOptions& o,
                          CosseratScratch& S, CosseratSolution& sol, Vec3& tip_B) {
    if (pastDeadline(o)) return CosseratStatus::TimedOut;
    const Layout L = makeLayout(P.L.nf, 0);
    double* y = S.b(S.Y);
    initialState(P, L, x, y);
    Integration integ{P, L, o, S, sol};
    integ.refine = 2;
    integ.recordNodes = false;
    if (o.integrator == Integrator::Rk45)
        integ.replay(y);
    else
        integ.fixed(y);
    ++sol.integrations;
    for (int i = 0; i < L.size; ++i)
        if (!std::isfinite(y[i])) return CosseratStatus::NonFiniteResult;
    tip_B = Eigen::Map<const Vec3>(y + kP);
    return CosseratStatus::Converged;
}

// ------------------------------------------------------------------------------------------------
// Setup of one solve: segments, coefficients, intervals.
// ------------------------------------------------------------------------------------------------

/// Fills ws.segments, the coefficients and the intervals; sets sol.config on failure.
CosseratStatus prepare(const Robot& robot, const Configuration& q,
                       const std::vector<PointForce>* forces, CosseratWorkspace& ws, Problem& P) {
    CosseratScratch& S = CosseratAccess::scratch(ws);
    CosseratSolution& sol = ws.solution;
    const CosseratOptions& o = ws.options();
    if (robot.tubeCount() != ws.tubeCount()) {
        sol.config = {ConfigIssue::WrongTubeCount, -1};
        return CosseratStatus::InvalidConfiguration;
    }
    sol.config = computeSegments(robot, q, ws.segments);
    if (!sol.config.ok()) return CosseratStatus::InvalidConfiguration;
    const SegmentList& segs = ws.segments;
    const double sTip = segs.tipArcLength();
    const Vec3 g_B = o.gravity ? robot.gravity_B() : Vec3::Zero();

    // Tubes in front of the base: those present in the first segment (always 0 .. nf-1).
    int nf = 0;
    while (nf < robot.tubeCount() && (segs.items[0].present >> nf) & 1u) ++nf;

    Vec3 weight = Vec3::Zero();
    for (int j = 0; j < segs.count; ++j) {
        const Segment& sg = segs.items[j];
        SegCoeff& c = S.coeff[j];
        c.tubes = 0;
        while (c.tubes < nf && (sg.present >> c.tubes) & 1u) ++c.tubes;
        c.invEI = 1.0 / sg.EI;
        c.f_B = c.fFull = sg.massPerLength * g_B;
        weight += sg.length() * c.f_B;
        for (int i = 0; i < kMaxTubes; ++i) c.eiK[i] = c.rK[i] = c.kappa[i] = 0.0;
        for (int i = 0; i < c.tubes; ++i) {
            if (!((sg.curved >> i) & 1u)) continue;
            const Tube& t = robot.tubes[i];
            c.kappa[i] = t.curvature;
            c.eiK[i] = t.bendingStiffness() * t.curvature;
            c.rK[i] = c.eiK[i] / t.torsionalStiffness();
        }
    }

    // Point forces: checked, sorted (insertion sort: a handful, no allocation).
    int nForces = 0;
    Vec3 forceSum = Vec3::Zero();
    if (forces) {
        if (static_cast<int>(forces->size()) > o.maxPointForces) return CosseratStatus::InvalidLoad;
        for (const PointForce& f : *forces) {
            if (!std::isfinite(f.s) || !f.force_B.allFinite())
                return CosseratStatus::NonFiniteInput;
            if (!(f.s > kSegmentMergeTolerance && f.s <= sTip + kSegmentMergeTolerance))
                return CosseratStatus::InvalidLoad;
            int k = nForces++;
            while (k > 0 && S.forces[k - 1].s > f.s) {
                S.forces[k] = S.forces[k - 1];
                --k;
            }
            S.forces[k] = f;
            forceSum += f.force_B;
        }
    }

    // Intervals: each segment, split at the point forces strictly inside it. A force within
    // the merge tolerance of an interval's end jumps there; after each interval every force up
    // to its end is consumed, so no interval is shorter than the tolerance.
    int nv = 0;
    int fi = 0;
    for (int j = 0; j < segs.count; ++j) {
        const Segment& sg = segs.items[j];
        const int tubesNext = j + 1 < segs.count ? S.coeff[j + 1].tubes : 0;
        double s0 = sg.sBegin;
        for (;;) {
            Interval& iv = S.intervals[nv++];
            iv.seg = j;
            iv.s0 = s0;
            iv.jump.setZero();
            const bool split = fi < nForces && S.forces[fi].s < sg.sEnd - kSegmentMergeTolerance;
            iv.s1 = split ? S.forces[fi].s : sg.sEnd;
            iv.tubesAfter = split ? S.coeff[j].tubes : tubesNext;
            while (fi < nForces && S.forces[fi].s <= iv.s1 + kSegmentMergeTolerance)
                iv.jump += S.forces[fi++].force_B;
            iv.jumpFull = iv.jump;
            if (!split) break;
            s0 = iv.s1;
        }
    }
    S.intervalCount = nv;

    P.L = makeLayout(nf, 0);
    P.lengthRef = sTip;
    P.stiffnessRef = segs.items[0].EI;
    P.scale = sTip / segs.items[0].EI;
    P.mzWeight = o.mzWeight;
    for (int i = 0; i < kMaxTubes; ++i) P.GJ[i] = P.alpha[i] = P.beta[i] = P.rOverMax[i] = 0.0;
    for (int i = 0; i < nf; ++i) {
        P.GJ[i] = robot.tubes[i].torsionalStiffness();
        P.rOverMax[i] = 0.5 * robot.tubes[i].outerDiameter / robot.tubes[i].maxStrain;
        P.alpha[i] = q.alpha[i];
        P.beta[i] = q.beta[i];
    }
    // n(0) = F_tip + sum F_k + weight in front of the base (forward); set by the caller else.
    P.n0 = forceSum + weight;
    sol.tubesInFront = nf;
    return CosseratStatus::Converged;
}

// ------------------------------------------------------------------------------------------------
// Newton / Gauss-Newton with backtracking.
// ------------------------------------------------------------------------------------------------

struct Outcome {
    CosseratStatus status = CosseratStatus::NotConverged;
    double residual = std::numeric_limits<double>::infinity();
    double conditioning = std::numeric_limits<double>::quiet_NaN();  // at a converged x
};

/// Smallest singular value of the dimensionless shooting Jacobian (CosseratOptions::
/// singularTolerance). The rows are moments scaled by L / EI_0 (bending angles) already; the
/// unknowns are scaled the same way, a base moment m as m L / EI_0 and a base torsion u_iz as
/// its torsional moment G_i J_i u_iz L / EI_0. So a straight unloaded tube has singular values
/// 1 whatever the tubes' stiffnesses (scaling a torsion by L alone would make a thin inner
/// tube's row small and the Jacobian look singular where nothing is). JacobiSVD on the
/// fixed-capacity matrix: no allocation, and at most 10 x 10.
double conditioning(const Problem& P, const MatJ& J) {
    if (P.L.K == 0) return std::numeric_limits<double>::quiet_NaN();
    MatJ Js = J;
    const double toMoment = P.stiffnessRef / P.lengthRef;  // d x / d (scaled x) = EI_0 / L
    for (int k = 0; k < P.L.K; ++k) {
        int tube = -1;  // the tube whose torsion unknown k is, or -1 for a moment
        switch (P.kind) {
            case Kind::Forward:
                tube = k - 2;
                break;
            case Kind::InverseMz:
                tube = k + 1;
                break;
            case Kind::InverseLs:
                tube = k;
                break;
        }
        Js.col(k) *= tube < 0 ? toMoment : toMoment / P.GJ[tube];
    }
    const Eigen::JacobiSVD<MatJ> svd(Js);
    const auto& sv = svd.singularValues();
    return sv(sv.size() - 1);
}

/// Newton (square) or Gauss-Newton (least squares) from x; iterations counts accepted steps
/// (added to the caller's count; at most options.maxIterations of them in this run).
Outcome newton(const Problem& P, VecX& x, CosseratWorkspace& ws, int& iterations) {
    const int iterationsBefore = iterations;
    CosseratScratch& S = CosseratAccess::scratch(ws);
    CosseratSolution& sol = ws.solution;
    const CosseratOptions& o = ws.options();
    const int K = P.L.K;
    const bool adaptive = o.integrator == Integrator::Rk45;
    const bool leastSquares = P.rows > K;
    const double tol = o.residualTolerance;
    Mesh mesh = adaptive ? Mesh::Adapt : Mesh::Fixed;

    VecR r, rt;
    MatJ J, Jt;
    Outcome out;
    CosseratStatus st = evaluate(P, x.data(), mesh, true, o, S, sol, r, J);
    if (st != CosseratStatus::Converged) {
        out.status = st;
        return out;
    }
    double rn = r.norm();
    // RK45: Newton iterates on the mesh adapted at the start, so that the residual is a smooth
    // function of x. If x moved far (initial residual above 1e-6 rad), the mesh is re-adapted
    // once at the solution and the solution polished on it.
    bool readapt = adaptive && rn > 1e-6;
    if (adaptive) mesh = Mesh::Replay;
    bool atX = true;  // the nodes in sol belong to x
    VecX dx, xt;
    for (;;) {
        bool converged = rn <= tol;
        if (!converged && K > 0) {
            dx = J.colPivHouseholderQr().solve(-r);
            if (!dx.allFinite()) break;
            // Least squares: stationary once the Gauss-Newton correction changes the residual
            // by less than the tolerance.
            if (leastSquares && (J * dx).norm() <= tol) converged = true;
        }
        if (converged) {
            if (readapt) {
                readapt = false;
                st = evaluate(P, x.data(), Mesh::Adapt, true, o, S, sol, r, J);
                if (st != CosseratStatus::Converged) {
                    out.status = st;
                    return out;
                }
                rn = r.norm();
                continue;
            }
            out.status = CosseratStatus::Converged;
            out.residual = rn;
            out.conditioning = conditioning(P, J);
            return out;
        }
        if (K == 0 || iterations - iterationsBefore >= o.maxIterations) break;
        // Backtracking: halve the step until the residual norm decreases (at most 12 times).
        double t = 1.0;
        bool accepted = false;
        for (int ls = 0; ls < 12; ++ls, t *= 0.5) {
            xt = x + t * dx;
            st = evaluate(P, xt.data(), mesh, true, o, S, sol, rt, Jt);
            atX = false;
            if (st == CosseratStatus::TooManySteps || st == CosseratStatus::TimedOut) {
                out.status = st;
                return out;
            }
            if (st != CosseratStatus::Converged) continue;
            const double rtn = rt.norm();
            if (rtn < rn || rtn <= tol) {
                accepted = true;
                x = xt;
                r = rt;
                J = Jt;
                rn = rtn;
                atX = true;
                break;
            }
        }
        if (!accepted) break;
        ++iterations;
    }
    // Not converged: leave the best iterate's nodes in the solution.
    if (!atX) evaluate(P, x.data(), mesh, false, o, S, sol, r, J);
    out.status = CosseratStatus::NotConverged;
    out.residual = rn;
    return out;
}

void fillSolution(const Problem& P, const Configuration& q, int tubes, CosseratScratch& S,
                  CosseratSolution& sol) {
    const int nf = P.L.nf;
    sol.baseTorsion.fill(0.0);
    sol.endTorsion.fill(0.0);
    for (int i = 0; i < kMaxTubes; ++i) sol.baseAngle[i] = i < tubes ? q.alpha[i] : 0.0;
    if (sol.count == 0) return;
    const int last = sol.count - 1;
    sol.base_B = {sol.n_B[0], sol.m_B[0]};
    sol.tip_B = {sol.n_B[last], sol.m_B[last]};
    sol.tipPose_B = sol.pose_B(last);
    for (int i = 0; i < nf; ++i) {
        sol.baseTorsion[i] = sol.torsion[0][i];
        sol.baseAngle[i] = sol.angle[0][i];
        sol.endTorsion[i] = S.endUz[i];
    }
}

void finish(CosseratSolution& sol, CosseratStatus status, Clock::time_point start) {
    sol.status = status;
    sol.converged = status == CosseratStatus::Converged;
    // The nodes stay for diagnostics when there is a shape to look at (the best iterate, or a
    // converged but unresolved, near-singular or beyond-strain solution); callers check
    // converged.
    if (status != CosseratStatus::Converged && status != CosseratStatus::NotConverged &&
        status != CosseratStatus::Unresolved && status != CosseratStatus::NearSingular &&
        status != CosseratStatus::BeyondStrain)
        sol.count = 0;
    sol.timeMs = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void resetSolution(CosseratSolution& sol) {
    sol.status = CosseratStatus::NotConverged;
    sol.converged = false;
    sol.residual = std::numeric_limits<double>::infinity();
    sol.iterations = 0;
    sol.integrations = 0;
    sol.count = 0;
    sol.resolution = std::numeric_limits<double>::quiet_NaN();
    sol.conditioning = std::numeric_limits<double>::quiet_NaN();
    sol.strainRatio = std::numeric_limits<double>::quiet_NaN();
    sol.strainTube = -1;
    sol.strainS = std::numeric_limits<double>::quiet_NaN();
    sol.config = {};
    sol.tubesInFront = 0;
    sol.base_B = {};
    sol.tip_B = {};
    sol.tipPose_B = {};
}

/// Every external load times lambda (tip wrench, point forces, weight; inverse: the measured
/// wrench, which contains the weight): the homotopy of the continuation below.
void scaleLoads(Problem& P, const Problem& full, CosseratWorkspace& ws, double lambda) {
    CosseratScratch& S = CosseratAccess::scratch(ws);
    P.n0 = lambda * full.n0;
    P.m0 = lambda * full.m0;
    P.tipMoment = lambda * full.tipMoment;
    for (int j = 0; j < ws.segments.count; ++j) S.coeff[j].f_B = lambda * S.coeff[j].fFull;
    for (int v = 0; v < S.intervalCount; ++v)
        S.intervals[v].jump = lambda * S.intervals[v].jumpFull;
}

/// Most Newton runs of one continuation.
constexpr int kMaxContinuationRuns = 40;

/// Cold starts that fail at full load: follow the solution from the unloaded robot (no moment,
/// no torsion as the first guess) to the full load, with a secant predictor and a load step
/// that doubles after a success (at most 0.5) and halves after a failure (down to 1/256).
Outcome continuation(const Problem& full, CosseratWorkspace& ws, VecX& x, int& iterations) {
    Problem P = full;
    scaleLoads(P, full, ws, 0.0);
    x = VecX::Zero(full.L.K);
    Outcome out = newton(P, x, ws, iterations);
    double lambda = 0.0, step = 0.25, lambdaPrev = 0.0;
    VecX xPrev = x, xt;
    bool havePrev = false;
    for (int runs = 1;
         out.status == CosseratStatus::Converged && lambda < 1.0 && runs < kMaxContinuationRuns;
         ++runs) {
        const double trial = std::min(1.0, lambda + step);
        xt = x;
        if (havePrev) xt += (x - xPrev) * ((trial - lambda) / (lambda - lambdaPrev));
        scaleLoads(P, full, ws, trial);
        int it = 0;
        const Outcome o = newton(P, xt, ws, it);
        iterations += it;
        if (o.status == CosseratStatus::TooManySteps || o.status == CosseratStatus::TimedOut) {
            out = o;
            break;
        }
        if (o.status == CosseratStatus::Converged) {
            xPrev = x;
            lambdaPrev = lambda;
            havePrev = true;
            x = xt;
            lambda = trial;
            step = std::min(0.5, 2.0 * step);
            out = o;
        } else {
            step *= 0.5;
            if (step < 1.0 / 256) {
                out = o;
                break;
            }
        }
    }
    scaleLoads(P, full, ws, 1.0);
    if (out.status == CosseratStatus::Converged && lambda == 1.0) return out;
    // Failed: leave the shape of the last iterate under the full load, flagged unconverged.
    if (out.status == CosseratStatus::Converged) out.status = CosseratStatus::NotConverged;
    VecR r;
    MatJ J;
    const Mesh mesh = ws.options().integrator == Integrator::Rk45 ? Mesh::Adapt : Mesh::Fixed;
    CosseratScratch& S = CosseratAccess::scratch(ws);
    if (evaluate(full, x.data(), mesh, false, ws.options(), S, ws.solution, r, J) ==
        CosseratStatus::Converged)
        out.residual = r.norm();
    return out;
}

/// Runs Newton from the warm start (if any), then cold, then (if that fails too) the load
/// continuation. Sets sol.iterations and sol.residual.
CosseratStatus solveWithRetry(const Problem& P, bool haveWarm, const VecX& warm, const VecX& cold,
                              CosseratWorkspace& ws, VecX& x) {
    CosseratSolution& sol = ws.solution;
    auto done = [&](const Outcome& o) {
        sol.residual = o.residual;
        sol.conditioning = o.conditioning;
        return o.status;
    };
    auto retry = [](CosseratStatus st) {
        return st == CosseratStatus::NotConverged || st == CosseratStatus::NonFiniteResult;
    };
    int it = 0;
    Outcome out;
    if (haveWarm) {
        x = warm;
        out = newton(P, x, ws, it);
        sol.iterations = it;
        if (!retry(out.status)) return done(out);
    }
    x = cold;
    out = newton(P, x, ws, it);
    sol.iterations = it;
    if (!retry(out.status) || !ws.options().loadContinuation || P.L.K == 0) return done(out);
    out = continuation(P, ws, x, it);
    sol.iterations = it;
    return done(out);
}

/// The validity check (header): the largest eps_i / max_strain_i over the nodes and the tubes
/// present there, eps_i = r_i |u_i,xy - u*_i,xy|. Since u_i = Rot_z(psi_i)^T u and rotations
/// keep lengths, |u_i - u*_i| = |u_xy - Rot_z(psi_i) u*_i| with Rot_z(psi) (0, kappa) =
/// kappa (-sin psi, cos psi), and u_xy as in rhs(). A node at a break point (the next node's
/// step lies in another segment) is evaluated with both segments' coefficients: u jumps there
/// with the stiffness, m and psi do not. One pass over the nodes, no allocation.
void measureStrain(const Problem& P, const CosseratScratch& S, CosseratSolution& sol) {
    double best = -1.0;  // of (eps_i / max_strain_i)^2
    int bestTube = -1, bestNode = 0;
    auto at = [&](int j, int seg) {
        const SegCoeff& c = S.coeff[seg];
        const Mat3& R = sol.R_B[j];
        const Vec3& m = sol.m_B[j];
        const auto& psi = sol.angle[j];
        std::array<double, kMaxTubes> cs{}, sn{};
        double bx = R.col(0).dot(m), by = R.col(1).dot(m);  // (R^T m)_xy
        for (int i = 0; i < c.tubes; ++i) {
            sinCosAny(psi[i], sn[i], cs[i]);
            bx -= c.eiK[i] * sn[i];
            by += c.eiK[i] * cs[i];
        }
        const double ux = bx * c.invEI, uy = by * c.invEI;
        for (int i = 0; i < c.tubes; ++i) {
            const double dx = ux + c.kappa[i] * sn[i], dy = uy - c.kappa[i] * cs[i];
            const double e = (dx * dx + dy * dy) * (P.rOverMax[i] * P.rOverMax[i]);
            if (e > best || std::isnan(e)) {  // NaN wins: it is not within bounds
                best = e;
                bestTube = i;
                bestNode = j;
            }
        }
    };
    for (int j = 0; j < sol.count; ++j) {
        const int seg = sol.segment[j];
        at(j, seg);
        if (j + 1 < sol.count && sol.segment[j + 1] != seg) at(j, sol.segment[j + 1]);
    }
    if (bestTube < 0) return;
    sol.strainRatio = std::sqrt(best);
    sol.strainTube = bestTube;
    sol.strainS = sol.s[bestNode];
}

/// A converged solution (nodes in ws.solution at x, conditioning set) checked as the header
/// says: NearSingular below singularTolerance, else Unresolved if the tip moves more than
/// resolutionTolerance when the steps are halved, else BeyondStrain if a tube's bending strain
/// exceeds its max_strain, else Converged. The resolution is measured whatever the
/// conditioning, the strain whenever the solution is resolved, for diagnostics.
CosseratStatus assess(const Problem& P, const VecX& x, CosseratWorkspace& ws) {
    CosseratSolution& sol = ws.solution;
    const CosseratOptions& o = ws.options();
    if (std::isfinite(o.resolutionTolerance) && sol.count > 0) {
        Vec3 fine = Vec3::Zero();
        const CosseratStatus st =
            refinedTip(P, x.data(), o, CosseratAccess::scratch(ws), sol, fine);
        if (st == CosseratStatus::TimedOut) return st;
        sol.resolution = st == CosseratStatus::Converged ? (fine - sol.p_B[sol.count - 1]).norm()
                                                         : std::numeric_limits<double>::infinity();
    }
    const bool resolved = !(sol.resolution > o.resolutionTolerance);
    if (o.strainCheck && resolved && sol.count > 0)
        measureStrain(P, CosseratAccess::scratch(ws), sol);
    if (sol.conditioning < o.singularTolerance) return CosseratStatus::NearSingular;
    if (!resolved) return CosseratStatus::Unresolved;
    if (sol.strainTube >= 0 && !std::isfinite(sol.strainRatio))
        return CosseratStatus::NonFiniteResult;
    if (sol.strainRatio > 1.0) return CosseratStatus::BeyondStrain;
    return CosseratStatus::Converged;
}

/// Whether a solve's unknowns make the next warm start: a resolved solution, near-singular or
/// not (tracking along a branch up to its fold is what the robot does); never an unresolved one
/// (an artefact of the mesh would capture the next solves), nor a beyond-strain one (outside
/// the envelope: the next solve starts from a valid one or cold).
bool keepsWarmStart(CosseratStatus st, const CosseratSolution& sol, const CosseratOptions& o) {
    return st == CosseratStatus::Converged ||
           (st == CosseratStatus::NearSingular && !(sol.resolution > o.resolutionTolerance));
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Public entry points
// ------------------------------------------------------------------------------------------------

const CosseratSolution& solveForward(const Robot& robot, const Configuration& q,
                                     const TipLoad& load, CosseratWorkspace& ws) noexcept {
    const auto start = Clock::now();
    CosseratSolution& sol = ws.solution;
    resetSolution(sol);
    if (!load.force_B.allFinite() || !load.moment_B.allFinite()) {
        finish(sol, CosseratStatus::NonFiniteInput, start);
        return sol;
    }
    Problem P;
    P.kind = Kind::Forward;
    CosseratStatus st = prepare(robot, q, &load.pointForces, ws, P);
    if (st != CosseratStatus::Converged) {
        finish(sol, st, start);
        return sol;
    }
    const int nf = P.L.nf;
    P.L = makeLayout(nf, nf + 2);
    P.rows = nf + 2;
    P.n0 += load.force_B;
    P.tipMoment = load.moment_B;

    // Cold guess: the moment about B's origin of all loads on the straight, undeformed robot.
    const SegmentList& segs = ws.segments;
    const double sTip = segs.tipArcLength();
    const Vec3 ez = Vec3::UnitZ();
    Vec3 m0 = load.moment_B + (sTip * ez).cross(load.force_B);
    for (const PointForce& f : load.pointForces) m0 += (f.s * ez).cross(f.force_B);
    const CosseratScratch& S = CosseratAccess::scratch(ws);
    for (int j = 0; j < segs.count; ++j) {
        const Segment& sg = segs.items[j];
        m0 += (0.5 * (sg.sBegin + sg.sEnd) * ez).cross(sg.length() * S.coeff[j].f_B);
    }
    VecX cold = VecX::Zero(nf + 2);
    cold(0) = m0.x();
    cold(1) = m0.y();
    VecX warm(nf + 2);
    const bool haveWarm = ws.options().warmStart && S.forwardN == nf;
    if (haveWarm)
        for (int k = 0; k < nf + 2; ++k) warm(k) = S.forwardX[k];

    VecX x;
    st = solveWithRetry(P, haveWarm, warm, cold, ws, x);
    if (st == CosseratStatus::Converged) st = assess(P, x, ws);
    CosseratScratch& Sm = CosseratAccess::scratch(ws);
    if (keepsWarmStart(st, sol, ws.options())) {
        for (int k = 0; k < nf + 2; ++k) Sm.forwardX[k] = x(k);
        Sm.forwardN = nf;
    }
    fillSolution(P, q, robot.tubeCount(), Sm, sol);
    finish(sol, st, start);
    return sol;
}

const CosseratSolution& solveInverse(const Robot& robot, const Configuration& q, const Wrench& w_B,
                                     CosseratWorkspace& ws) noexcept {
    const auto start = Clock::now();
    CosseratSolution& sol = ws.solution;
    resetSolution(sol);
    if (!w_B.allFinite()) {
        finish(sol, CosseratStatus::NonFiniteInput, start);
        return sol;
    }
    Problem P;
    const InverseTorsion mode = ws.options().inverseTorsion;
    P.kind = mode == InverseTorsion::MeasuredMz ? Kind::InverseMz : Kind::InverseLs;
    CosseratStatus st = prepare(robot, q, nullptr, ws, P);
    if (st != CosseratStatus::Converged) {
        finish(sol, st, start);
        return sol;
    }
    const int nf = P.L.nf;
    const int K = P.kind == Kind::InverseMz ? nf - 1 : nf;
    P.L = makeLayout(nf, K);
    P.rows = P.kind == Kind::InverseMz ? nf - 1 : nf + 1;
    P.n0 = w_B.force;  // the measured force is n(0); the weight is already in it
    P.m0 = w_B.moment;

    CosseratScratch& S = CosseratAccess::scratch(ws);
    VecX cold = VecX::Zero(K);  // untwisted tubes (MeasuredMz: tube 1 takes all of m_z)
    VecX warm(K);
    const bool haveWarm = ws.options().warmStart && S.inverseN == nf && S.inverseMode == mode;
    if (haveWarm)
        for (int k = 0; k < K; ++k) warm(k) = S.inverseX[k];
    VecX x;
    st = solveWithRetry(P, haveWarm, warm, cold, ws, x);
    if (st == CosseratStatus::Converged) st = assess(P, x, ws);
    if (keepsWarmStart(st, sol, ws.options())) {
        for (int k = 0; k < K; ++k) S.inverseX[k] = x(k);
        S.inverseN = nf;
        S.inverseMode = mode;
    }
    fillSolution(P, q, robot.tubeCount(), S, sol);
    finish(sol, st, start);
    return sol;
}

bool evaluateForwardShooting(const Robot& robot, const Configuration& q, const TipLoad& load,
                             const Eigen::VectorXd& x, CosseratWorkspace& ws, Eigen::VectorXd& r,
                             Eigen::MatrixXd& J) {
    CosseratSolution& sol = ws.solution;
    resetSolution(sol);
    if (!load.force_B.allFinite() || !load.moment_B.allFinite() || !x.allFinite()) return false;
    Problem P;
    P.kind = Kind::Forward;
    if (prepare(robot, q, &load.pointForces, ws, P) != CosseratStatus::Converged) return false;
    const int nf = P.L.nf;
    if (x.size() != nf + 2) return false;
    P.L = makeLayout(nf, nf + 2);
    P.rows = nf + 2;
    P.n0 += load.force_B;
    P.tipMoment = load.moment_B;
    CosseratScratch& S = CosseratAccess::scratch(ws);
    const Mesh mesh = ws.options().integrator == Integrator::Rk45 ? Mesh::Adapt : Mesh::Fixed;
    VecR rr;
    MatJ JJ;
    const VecX xx = x;
    if (evaluate(P, xx.data(), mesh, true, ws.options(), S, sol, rr, JJ) !=
        CosseratStatus::Converged)
        return false;
    r = rr;
    J = JJ;
    return true;
}

int resampleCentreline(const CosseratSolution& sol, double spacing, Backbone& out) {
    out.count = 0;
    if (sol.count < 1 || !(spacing > 0.0) || !std::isfinite(spacing)) return 0;
    const double sTip = sol.s[sol.count - 1];
    if (!(sTip / spacing < 1073741824.0)) return 0;  // 2^30 samples: the int count would overflow
    // Samples at k spacing below the tip, then the tip itself (unless a grid point is within
    // 1 nm of it: a sliver sample would only repeat the tip).
    const int grid = static_cast<int>(std::floor(sTip / spacing * (1.0 + 1e-12)));
    int n = grid + 1;
    if (sTip - grid * spacing > kSegmentMergeTolerance) ++n;
    const auto need = static_cast<std::size_t>(n);
    if (out.s.size() < need) {
        out.s.resize(need);
        out.p_B.resize(need);
        out.R_B.resize(need);
        out.segment.resize(need);
    }
    int node = 0;
    for (int k = 0; k < n; ++k) {
        const double s = k <= grid ? std::min(k * spacing, sTip) : sTip;
        while (node + 1 < sol.count - 1 && sol.s[node + 1] < s) ++node;
        const int a = node;
        const int b = std::min(node + 1, sol.count - 1);
        const double h = sol.s[b] - sol.s[a];
        out.s[k] = s;
        out.segment[k] = sol.segment[b];
        if (h <= 0.0) {
            out.p_B[k] = sol.p_B[a];
            out.R_B[k] = sol.R_B[a];
            continue;
        }
        const double t = std::clamp((s - sol.s[a]) / h, 0.0, 1.0);
        // Cubic Hermite basis on [0, 1]; the tangents are dp/ds = R e_z (exact in the model).
        const double t2 = t * t, t3 = t2 * t;
        const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2,
                     h11 = t3 - t2;
        out.p_B[k] = h00 * sol.p_B[a] + h10 * h * sol.R_B[a].col(2) + h01 * sol.p_B[b] +
                     h11 * h * sol.R_B[b].col(2);
        const Eigen::Quaterniond qa(sol.R_B[a]), qb(sol.R_B[b]);
        out.R_B[k] = qa.slerp(t, qb).normalized().toRotationMatrix();
    }
    out.count = n;
    return n;
}

}  // namespace ctr
