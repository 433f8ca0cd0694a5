#pragma once
/// What the GUI says about the estimator's statuses (issue 8), in one place for the status bar
/// (app/gui) and the 3D view's text (ui/view3d). Plain C++ over ctr/status.h: the words are
/// statusWord()'s, the sentences toString()'s, so the GUI reads like the CLI's files.

#include <string>

#include "ctr/status.h"
#include "ctr/types.h"

namespace ctr::ui {

/// The non-ok statuses that occurred, each as its statusWord and count, in the order of
/// EstimateStatus, joined by " · " (U+00B7, UTF-8): "outlier 3 · saturated 1". Statuses with a
/// count of 0 (or less) are left out, and so is ok; empty when no sample failed.
std::string statusCountsText(const StatusCounts& counts);

/// The 3D view's two text lines for one snapshot.
struct SceneText {
    std::string readout;  ///< "tip  x 12.3  y -4.0  z 300.1 mm   Algorithm 1   t 1.250 s"
    std::string warning;  ///< empty when the estimate is ok; else what is wrong with it
};

/// Which estimate the 3D view draws as the robot.
enum class DrawnShape { None, Algorithm1, Cosserat };

/// The read-out gives the drawn shape's tip only when the shape is valid and its tip finite:
/// an Algorithm 1 shape only when `status` (Algorithm 1's, the snapshot's) is ok, a Cosserat
/// shape (published only when its solve converged) whatever Algorithm 1 said. Otherwise it
/// reads "no valid shape". The warning names a status that is not ok ("Algorithm 1: outlier in
/// the wrench stream"), or says that nothing is drawn. Never "estimate ok", never "inf" or
/// "nan". tip_W_mm: the drawn shape's tip in the world frame, mm; t: the sample's time, s.
SceneText sceneText(EstimateStatus status, DrawnShape shape, const Vec3& tip_W_mm, double t);

/// The 3D view's warning while the estimate is stale (ctr::isStale): how long the source has
/// been silent and the time of its last sample: "STALE: no sensor data for 2.4 s (last sample
/// t 12.345 s); the shape is not live". The view greys the shape meanwhile.
std::string staleText(double silentSeconds, double lastSampleT);

}  // namespace ctr::ui
