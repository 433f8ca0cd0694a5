#include "ctr/session_registration.h"

#include <cmath>
#include <optional>
#include <stdexcept>

#include "ctr/estimator.h"

namespace ctr::session {

const char* toString(RegistrationMethod m) {
    return m == RegistrationMethod::Fiducials ? "fiducials" : "unloaded";
}

namespace {
bool sameConfiguration(const Configuration& a, const Configuration& b) {
    return a.tubeCount == b.tubeCount && a.alpha == b.alpha && a.beta == b.beta;
}
}  // namespace

RegistrationOutcome registerMarkers(const Robot& robot, const MarkerSeries& series,
                                    const Correspondence& correspondence,
                                    const RegistrationRequest& request, const ConfigurationAt& configAt) {
    if (request.fromT > request.toT) throw std::invalid_argument("registration: the window's start is after its end");
    const std::size_t first = series.frameAtOrAfter(request.fromT);
    std::size_t end = first;
    while (end < series.frames() && series.t[end] <= request.toT) ++end;
    if (end == first)
        throw RegistrationError("no marker frame in [" + std::to_string(request.fromT) + ", " +
                                std::to_string(request.toT) + "] s");
    RegistrationOutcome out;
    RegistrationPairs pairs;
    if (request.method == RegistrationMethod::Fiducials) {
        pairs = fiducialPairs(series, first, end, request.fiducials, &out.missing);
        out.frames = end - first;
    } else {
        if (!configAt) throw std::invalid_argument("registration: the unloaded method needs the configurations");
        const MarkerMatch match = matchMarkers(series.names, correspondence);
        EstimatorOptions unloaded;  // the robot file's unloaded shape: no load, no gravity
        unloaded.gravity = false;
        EstimatorWorkspace ws(robot, unloaded);
        std::vector<Vec3> predicted;
        std::optional<Configuration> shapeOf;  // the configuration ws.backbone is the shape of
        bool shapeOk = false;
        for (std::size_t f = first; f < end; ++f) {
            const Configuration q = configAt(series.t[f]);
            if (!shapeOf || !sameConfiguration(q, *shapeOf)) {
                shapeOk = estimate(robot, q, Wrench{}, ws).ok();
                shapeOf = q;
                if (shapeOk) predicted = predictMarkers_W(robot.X_WB, ws.backbone, correspondence, match);
            }
            if (!shapeOk) continue;
            addFramePairs(pairs, series, f, predicted);
            ++out.frames;
        }
    }
    out.registration = registerRigid(pairs, request.options);
    out.residualPerMarker = residualPerMarker(pairs, out.registration, series.markers());

    RegistrationDescription& d = out.description;
    d.method = toString(request.method);
    d.R_WT = out.registration.R_WT;
    d.t_WT = out.registration.t_WT;
    d.rmsResidualM = out.registration.rmsResidual;
    for (std::size_t k = 0; k < series.markers(); ++k)
        if (std::isfinite(out.residualPerMarker[k])) d.residualsM.emplace_back(series.names[k], out.residualPerMarker[k]);
    d.fromT = std::isfinite(request.fromT) ? request.fromT : series.t[first];
    d.toT = std::isfinite(request.toT) ? request.toT : series.t[end - 1];
    return out;
}

Correspondence correspondenceOf(const SessionInfo& info) {
    if (info.correspondence.empty()) return defaultCorrespondence();
    Correspondence c(info.correspondence.begin(), info.correspondence.end());
    checkCorrespondence(c);
    return c;
}

void saveRegistration(const std::string& dir, const RegistrationDescription& description) {
    SessionInfo info = readSessionJson(dir);
    info.registration = description;
    info.markerFrame = "tracker";
    writeSessionJson(dir, info);
}

}  // namespace ctr::session
