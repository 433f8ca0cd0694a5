#pragma once
/// The clock offset between a marker file and a session (issue 11, `import --offset`): with
/// t_session = t_file + offset, the offset that best lines up the markers' motion with the
/// estimate's, found by cross-correlating two speed signals (the tip marker's speed from the
/// file, the estimated tip's speed from the session). Speed rather than position: it needs no
/// registration (a rigid transform keeps speeds) and it peaks sharply at each move of a sweep.

#include <cstddef>
#include <stdexcept>
#include <vector>

#include "ctr/types.h"

namespace ctr {

/// The speed |dp/dt| (m/s) of a point sampled at times t (s, strictly increasing): central
/// differences inside, one-sided at the ends; NaN where a difference needs a NaN (occluded)
/// position. Throws std::invalid_argument if the sizes differ.
std::vector<double> pointSpeed(const std::vector<double>& t, const std::vector<Vec3>& p);

struct TimeOffsetOptions {
    double step = 0.005;          ///< s, the common resampling grid; the search's resolution
    double maxAbsOffset = 10.0;   ///< s, offsets searched: [-maxAbsOffset, maxAbsOffset]
    /// The least overlap of the two signals, as a fraction of the shorter one's duration, for
    /// an offset to be considered (a short overlap correlates by chance).
    double minOverlap = 0.5;
};

struct TimeOffset {
    double offset = 0;       ///< s, t_session = t_file + offset
    double correlation = 0;  ///< Pearson correlation of the two speeds at that offset, -1..1
    std::size_t samples = 0; ///< grid points both signals covered at that offset
};

/// The offset (t_session = t_file + offset) maximising the Pearson correlation of the file's
/// signal (tFile, vFile) shifted by it with the session's (tSession, vSession). Both are
/// resampled by linear interpolation on grids of options.step (NaN samples, and gaps between
/// valid samples longer than 4 steps, are left out); offsets on that grid are tried, and the
/// best is refined between its neighbours by a parabola (sub-step resolution). Throws
/// std::invalid_argument for sizes that differ, times that do not increase, options out of
/// range; std::runtime_error "no offset in [-max, max] s gives an overlap of ..." when none
/// qualifies or a signal is constant over the overlap.
TimeOffset estimateTimeOffset(const std::vector<double>& tFile, const std::vector<double>& vFile,
                              const std::vector<double>& tSession,
                              const std::vector<double>& vSession,
                              const TimeOffsetOptions& options = {});

}  // namespace ctr
