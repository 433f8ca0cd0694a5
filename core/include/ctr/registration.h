#pragma once
/// Registration of the tracker frame T into the world frame W (issue 11, "Markers";
/// CONVENTIONS.md "Frames"): the rigid transform X_WT, x_W = R_WT x_T + t_WT, that best maps
/// marker positions measured in T onto points known in W, in the least-squares sense
/// (Umeyama 1991, Eigen::umeyama, without scaling: a tracker measures in metres). It is kept
/// apart from the base pose, so gravity stays defined in W.
///
/// Two ways to get the point pairs, both pooled into RegistrationPairs:
///  - "unloaded": the markers of chosen frames paired with where the robot file's unloaded
///    shape puts them (the caller computes those in W, e.g. with ctr::predictMarkers_W of
///    ctr/marker_metrics.h, and adds each frame with addFramePairs);
///  - "fiducials": named points given in W, paired with the markers of the same name, each
///    averaged over a window of frames (fiducialPairs).

#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "ctr/markers.h"
#include "ctr/types.h"

namespace ctr {

/// Why a registration was refused. what() says why, with the figures.
class RegistrationError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// X_WT and how well it fits.
struct Registration {
    Mat3 R_WT = Mat3::Identity();
    Vec3 t_WT = Vec3::Zero();  ///< m
    double rmsResidual = 0;    ///< m, sqrt(mean |R_WT x_T + t_WT - x_W|^2) over the pairs used
    /// m, |R_WT x_T + t_WT - x_W| per input pair, in the input's order; NaN for a pair skipped
    /// (a NaN coordinate on either side).
    std::vector<double> residuals;
    std::size_t pairsUsed = 0;

    Vec3 apply(const Vec3& x_T) const { return R_WT * x_T + t_WT; }
    Pose X_WT() const { return {t_WT, R_WT}; }
};

/// When a point set is too degenerate to fix a rotation. Let sigma_1 >= sigma_2 >= sigma_3 be
/// the singular values of the n x 3 matrix of the centred points. The rms distance of the
/// points from their centroid along the principal axis is sigma_1 / sqrt(n); their rms
/// distance from the best-fit line through them is sqrt((sigma_2^2 + sigma_3^2) / n). A set is
/// refused as
///  - coincident when sigma_1 / sqrt(n) < minSpread,
///  - collinear when sqrt((sigma_2^2 + sigma_3^2) / n) < minSpread, or when
///    sigma_2 < minRatio sigma_1 (numerically collinear, whatever the scale).
/// The default minSpread, 1 mm, is about three times the rms distance from a line that the
/// paper's tracker noise (0.235 mm per axis: 0.33 mm across a line) gives a straight robot's
/// markers, so a straight robot is refused and one bent configuration of the paper's robot
/// (15 markers over 70 mm on a 95.5 mm radius: 2.15 mm rms from their line) passes. A
/// straight robot needs two or more configurations in the window.
struct RegistrationOptions {
    double minSpread = 1e-3;  ///< m
    double minRatio = 1e-3;
};

/// The rigid transform x_W = R_WT x_T + t_WT minimising the sum of squared distances over the
/// pairs (x_T[i], x_W[i]) (Eigen::umeyama(src, dst, false)); a pair with any NaN coordinate is
/// skipped. Throws std::invalid_argument if the sizes differ or a coordinate is infinite;
/// RegistrationError "fewer than 3 usable point pairs (N of M; K skipped for NaN)" and, for
/// either point set (x_T "markers (tracker frame)", x_W "reference points (world frame)"),
/// "... are coincident / collinear: ..." with the figures, by RegistrationOptions' rules.
Registration registerRigid(const std::vector<Vec3>& x_T, const std::vector<Vec3>& x_W,
                           const RegistrationOptions& options = {});

/// Point pairs pooled from several frames, with the marker each pair came from.
struct RegistrationPairs {
    std::vector<Vec3> x_T;            ///< m, tracker frame
    std::vector<Vec3> x_W;            ///< m, world frame
    std::vector<std::size_t> marker;  ///< the series' marker index of each pair
    std::size_t size() const { return x_T.size(); }
};

/// The "unloaded" method: appends the pairs of one frame, marker k of `series` (in T) with
/// predicted_W[k] (where the unloaded model puts marker k in W; NaN for a marker with no
/// prediction: unmatched, or beyond the backbone). Pairs where either side is NaN (occluded)
/// are not added. Throws std::invalid_argument if predicted_W.size() != series.markers() or
/// frame >= series.frames().
void addFramePairs(RegistrationPairs& pairs, const MarkerSeries& series, std::size_t frame,
                   std::span<const Vec3> predicted_W);

/// registerRigid(pairs.x_T, pairs.x_W, options): residuals follow the pairs.
inline Registration registerRigid(const RegistrationPairs& pairs,
                                  const RegistrationOptions& options = {}) {
    return registerRigid(pairs.x_T, pairs.x_W, options);
}

/// A named point whose position in W is known.
struct Fiducial {
    std::string name;  ///< the marker name it is measured as
    Vec3 p_W;          ///< m
};

/// The "fiducials" method: for each fiducial, the marker of the same name (exact match), its
/// position averaged over frames [frameBegin, frameEnd) where it is not occluded, paired with
/// the fiducial's p_W. A fiducial without such a marker, or never seen in the window, gives no
/// pair; its name is appended to *missing (if given). Throws std::invalid_argument for a
/// window outside the series.
RegistrationPairs fiducialPairs(const MarkerSeries& series, std::size_t frameBegin,
                                std::size_t frameEnd, const std::vector<Fiducial>& fiducials,
                                std::vector<std::string>* missing = nullptr);

/// Residual per marker of a registration computed from `pairs`: for each marker index that
/// has pairs, the rms of its pairs' residuals (m), NaN for a marker without pairs. The result
/// has `markers` entries (series.markers()). Throws std::invalid_argument if
/// registration.residuals does not have one entry per pair or a marker index is >= markers.
std::vector<double> residualPerMarker(const RegistrationPairs& pairs,
                                      const Registration& registration, std::size_t markers);

}  // namespace ctr
