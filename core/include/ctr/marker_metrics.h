#pragma once
/// The paper's error metrics against tracked markers (issue 11, "Markers"; the paper's
/// Table 5): each marker sits at a configured arc length from the tip (the correspondence);
/// its error in a frame is the Euclidean distance, in W, between the estimated backbone's
/// point at that arc length and the registered marker. Per session: the mean, the sample
/// standard deviation and the maximum of those distances over every matched marker of every
/// frame ("backbone"), and of the tip marker's alone ("tip"). The paper calls the mean "MAE";
/// it is a mean of Euclidean distances (never of signed components), and the field names keep
/// the paper's word: mae_backbone_mm is that mean.
///
/// Occluded markers (NaN), markers matched to no correspondence entry and points beyond the
/// estimated backbone are skipped, never counted as zero.

#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "ctr/estimator.h"
#include "ctr/markers.h"

namespace ctr {

/// One marker of the correspondence: its name and where it sits on the robot.
struct MarkerCorrespondence {
    std::string name;
    double sFromTipM = 0;  ///< m, arc length from the tip back toward the base, >= 0
};
using Correspondence = std::vector<MarkerCorrespondence>;

/// The paper's markers: `count` of them `spacing` apart from the tip back, named "m1" (at the
/// tip) to "m<count>" (the simulator's markers, SimulatorOptions, in the same order: 15, 5 mm).
/// Throws std::invalid_argument for count < 1 or a spacing that is not finite and > 0.
Correspondence defaultCorrespondence(int count = 15, double spacing = 0.005);

/// Throws std::invalid_argument naming the entry unless every name is non-empty and distinct
/// and every sFromTipM finite and >= 0.
void checkCorrespondence(const Correspondence& correspondence);

/// Arc lengths within this of 0 count as the tip (tipEntry).
inline constexpr double kTipArcTolerance = 1e-6;  ///< m
/// The entry at the tip: the one with the smallest sFromTipM if that is <= kTipArcTolerance,
/// else -1 (no tip error then).
int tipEntry(const Correspondence& correspondence);

/// Which correspondence entry each marker of a series is.
struct MarkerMatch {
    std::vector<int> entryOf;  ///< per series marker: its correspondence index, or -1
    bool byName = false;       ///< matched by name (else in order from the tip back)
    std::vector<std::string> unmatched;  ///< series markers with no entry, in series order
};

/// Matches a series' marker names to a correspondence.
///  - By name: if at least one series name equals an entry's name (exactly), every marker is
///    matched by name alone; markers whose name is in no entry stay unmatched (a stray or an
///    unlabelled marker is never taken for a robot marker).
///  - In order, when no name matches at all (a tracker's own names, "Unlabeled 1000", or
///    numbers): the series' markers, in the series' order (the file's column order), take the
///    entries from the tip back (increasing sFromTipM, ties in entry order); markers beyond
///    the last entry stay unmatched.
MarkerMatch matchMarkers(const std::vector<std::string>& names,
                         const Correspondence& correspondence);

/// Arc lengths this far outside the backbone's [s_0, s_tip] are taken as its end (rounding).
inline constexpr double kArcLengthTolerance = 1e-9;  ///< m
/// The backbone's point at arc length s from the base, in B: linear interpolation between the
/// two joints around s (joints sorted by s). std::nullopt outside [b.s[0], b.s[count - 1]]
/// (beyond kArcLengthTolerance; within it, the end joint) or for a backbone with no joints:
/// a marker beyond the estimated robot has no estimate, it is refused, never clamped.
std::optional<Vec3> pointAtArcLength(const Backbone& b, double s);

/// Where the backbone `b` (in B; X_WB the base pose, robot.X_WB) puts each marker of a
/// series, in W: marker k at arc length s_tip - sFromTipM of its entry. NaN for a marker that
/// is unmatched or beyond the backbone. For the "unloaded" registration (addFramePairs) give
/// it the unloaded shape. The result has match.entryOf.size() entries.
std::vector<Vec3> predictMarkers_W(const Pose& X_WB, const Backbone& b,
                                   const Correspondence& correspondence, const MarkerMatch& match);

/// The errors of one marker frame: errors_m[e] (m), for each correspondence entry e, is
/// |X_WB pointAtArcLength(b, s_tip - sFromTipM_e) - X_WT x_T| for the series marker matched
/// to e in frame `frame`, NaN when no marker is matched to e, it is occluded, or the point lies
/// beyond the backbone. X_WT is the registration (Registration::X_WT(); identity for markers
/// already in W). errors_m is resized to correspondence.size(). Throws std::invalid_argument
/// for frame >= series.frames() or a match of another size than series.markers().
void markerErrors(const Pose& X_WB, const Backbone& b, const Pose& X_WT,
                  const Correspondence& correspondence, const MarkerMatch& match,
                  const MarkerSeries& series, std::size_t frame, std::vector<double>& errors_m);

/// One frame's figures, for an error-vs-time plot: over its finite errors.
struct FrameError {
    std::size_t matched = 0;  ///< markers with an error (finite)
    double mean_m = 0;        ///< m, NaN if none
    double max_m = 0;         ///< m, NaN if none
    double tip_m = 0;         ///< m, the tip entry's error, NaN if none
};
FrameError frameError(std::span<const double> errors_m, int tipEntry);

/// The session figures of the paper's Table 5 (the issue's `evaluate` fields), in mm. NaN
/// where there is no data: a mean or maximum over nothing, a standard deviation of fewer than
/// two errors.
struct MarkerErrorSummary {
    std::size_t samples = 0;         ///< marker frames with at least one matched marker error
    std::size_t backbone_count = 0;  ///< errors behind the backbone figures
    std::size_t tip_count = 0;       ///< errors behind the tip figures
    double mae_backbone_mm = 0;      ///< mean of every matched marker's error in every frame
    double std_backbone_mm = 0;      ///< sample standard deviation (n - 1) of the same errors
    double max_backbone_mm = 0;
    double mae_tip_mm = 0;           ///< the same three over the tip marker's errors
    double std_tip_mm = 0;
    double max_tip_mm = 0;
    std::vector<double> mae_marker_mm;       ///< mean error of each correspondence entry
    std::vector<std::size_t> count_marker;   ///< errors behind each of those means
};

/// Accumulates markerErrors' frames into the session figures (Welford's running mean and
/// variance: one pass, stable). Frames are added in order; the result does not depend on
/// anything else.
class MarkerErrorAccumulator {
public:
    /// `entries` correspondence entries, the tip one `tipEntry` (-1: none).
    MarkerErrorAccumulator(std::size_t entries, int tipEntry);
    explicit MarkerErrorAccumulator(const Correspondence& correspondence)
        : MarkerErrorAccumulator(correspondence.size(), ctr::tipEntry(correspondence)) {}

    /// One marker frame's errors (m, one per entry, NaN skipped). Throws std::invalid_argument
    /// for another size than `entries`.
    void add(std::span<const double> errors_m);
    MarkerErrorSummary summary() const;

private:
    struct Stats {
        std::size_t n = 0;
        double mean = 0, m2 = 0, max = 0;
        void add(double x);
    };
    std::vector<Stats> m_marker;
    Stats m_backbone, m_tip;
    int m_tipEntry = -1;
    std::size_t m_samples = 0;
};

}  // namespace ctr
