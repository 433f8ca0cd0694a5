#pragma once
/// The registration X_WT of a session's markers (issue 11, "Registration ... from the unloaded
/// pose or from named fiducials; refused with a reason when the markers are degenerate; shows
/// the residual per marker; saved in session.json"): the point pairs of either method over a
/// time window, ctr::registerRigid on them, and the result as session.json's description. One
/// unit for every caller (the GUI's Registration dialog; `ctrsense-cli register` should call it
/// too). Plain C++ (core).

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "ctr/marker_metrics.h"
#include "ctr/markers.h"
#include "ctr/registration.h"
#include "ctr/robot.h"
#include "ctr/session.h"

namespace ctr::session {

enum class RegistrationMethod {
    /// Each marker frame's markers paired with where the robot file's unloaded shape
    /// (Algorithm 1, no load, no gravity) at the configuration in force puts them.
    Unloaded,
    /// Named points known in W paired with the markers of the same names, each averaged over
    /// the window (fiducialPairs).
    Fiducials,
};
/// "unloaded", "fiducials" (session.json's method names).
const char* toString(RegistrationMethod m);

struct RegistrationRequest {
    RegistrationMethod method = RegistrationMethod::Unloaded;
    /// The window, s from the session's start, inclusive; the markers' frames in it are used.
    double fromT = -std::numeric_limits<double>::infinity();
    double toT = std::numeric_limits<double>::infinity();
    std::vector<Fiducial> fiducials;  ///< Fiducials only (p_W in m)
    RegistrationOptions options;
};

/// The configuration in force at time t (s) (the Unloaded method's; config.csv's track).
using ConfigurationAt = std::function<Configuration(double t)>;

struct RegistrationOutcome {
    Registration registration;
    /// For session.json: the method, R_WT, t_WT, the rms residual, the residual per marker
    /// (rms over its pairs, m; markers with pairs only, in the series' order) and the window
    /// (the request's, or the markers' first and last frame times where it is unbounded).
    RegistrationDescription description;
    std::vector<double> residualPerMarker;  ///< m, per series marker; NaN: no pairs
    std::size_t frames = 0;                 ///< marker frames in the window (that gave pairs)
    std::vector<std::string> missing;       ///< Fiducials with no marker seen in the window
};

/// Registers `series` (markers.csv, in T) by `request`. `robot` gives X_WB and the unloaded
/// shape, `correspondence` where each marker sits (Unloaded), `configAt` the configurations
/// (Unloaded; unused for Fiducials). Throws RegistrationError with the core's reason (fewer
/// than 3 pairs, coincident or collinear sets, with the figures; "no marker frame in [a, b] s"),
/// std::invalid_argument for a window with fromT > toT.
RegistrationOutcome registerMarkers(const Robot& robot, const MarkerSeries& series,
                                    const Correspondence& correspondence,
                                    const RegistrationRequest& request,
                                    const ConfigurationAt& configAt = {});

/// The session's correspondence: session.json's, or the paper's markers (defaultCorrespondence)
/// when it names none. Throws std::invalid_argument naming the entry (checkCorrespondence).
Correspondence correspondenceOf(const SessionInfo& info);

/// Saves a registration into dir/session.json (its markers' frame becomes "tracker"), keeping
/// everything else; atomically (writeSessionJson). Throws SessionError naming the file.
void saveRegistration(const std::string& dir, const RegistrationDescription& description);

}  // namespace ctr::session
