#include "ctr/registration.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace ctr {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string mm(double metres) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3g mm", metres * 1e3);
    return buffer;
}

/// Throws RegistrationError if the columns of `points` (3 x n) are coincident or collinear by
/// RegistrationOptions' rules (registration.h).
void checkSpread(const Eigen::Matrix3Xd& points, const RegistrationOptions& options,
                 const char* what) {
    const auto n = static_cast<double>(points.cols());
    const Eigen::Matrix3Xd centred = points.colwise() - points.rowwise().mean();
    // Singular values of the 3 x n matrix: the same as those of its n x 3 transpose.
    const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
    const double along = sigma[0] / std::sqrt(n);
    const double across = std::sqrt((sigma[1] * sigma[1] + sigma[2] * sigma[2]) / n);
    if (!(along >= options.minSpread))
        throw RegistrationError(std::string(what) + " are coincident: their rms spread is " +
                                mm(along) + ", less than " + mm(options.minSpread));
    if (!(across >= options.minSpread) || !(sigma[1] >= options.minRatio * sigma[0]))
        throw RegistrationError(
            std::string(what) + " are collinear: rms distance " + mm(across) +
            " from their best-fit line, less than " + mm(options.minSpread) +
            " (or a singular value ratio below " + std::to_string(options.minRatio) +
            "); a straight robot needs two or more configurations in the window");
}

}  // namespace

Registration registerRigid(const std::vector<Vec3>& x_T, const std::vector<Vec3>& x_W,
                           const RegistrationOptions& options) {
    if (x_T.size() != x_W.size())
        throw std::invalid_argument("registerRigid: " + std::to_string(x_T.size()) +
                                    " tracker points, " + std::to_string(x_W.size()) +
                                    " world points");
    std::size_t used = 0;
    for (std::size_t i = 0; i < x_T.size(); ++i) {
        const bool nan = x_T[i].array().isNaN().any() || x_W[i].array().isNaN().any();
        if (!nan && !(x_T[i].allFinite() && x_W[i].allFinite()))
            throw std::invalid_argument("registerRigid: pair " + std::to_string(i) +
                                        " has an infinite coordinate");
        if (!nan) ++used;
    }
    if (used < 3)
        throw RegistrationError("fewer than 3 usable point pairs (" + std::to_string(used) +
                                " of " + std::to_string(x_T.size()) + "; " +
                                std::to_string(x_T.size() - used) + " skipped for NaN)");
    Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(used)), dst(3, static_cast<Eigen::Index>(used));
    for (std::size_t i = 0, j = 0; i < x_T.size(); ++i) {
        if (x_T[i].array().isNaN().any() || x_W[i].array().isNaN().any()) continue;
        src.col(static_cast<Eigen::Index>(j)) = x_T[i];
        dst.col(static_cast<Eigen::Index>(j)) = x_W[i];
        ++j;
    }
    checkSpread(src, options, "the markers (tracker frame)");
    checkSpread(dst, options, "the reference points (world frame)");

    // Umeyama (1991): the least-squares rotation with the reflection case handled (det = +1),
    // no scaling.
    const Eigen::Matrix4d X = Eigen::umeyama(src, dst, false);
    Registration r;
    r.R_WT = X.topLeftCorner<3, 3>();
    r.t_WT = X.topRightCorner<3, 1>();
    r.pairsUsed = used;
    r.residuals.resize(x_T.size());
    double sum = 0;
    for (std::size_t i = 0; i < x_T.size(); ++i) {
        if (x_T[i].array().isNaN().any() || x_W[i].array().isNaN().any()) {
            r.residuals[i] = kNaN;
            continue;
        }
        r.residuals[i] = (r.apply(x_T[i]) - x_W[i]).norm();
        sum += r.residuals[i] * r.residuals[i];
    }
    r.rmsResidual = std::sqrt(sum / static_cast<double>(used));
    return r;
}

void addFramePairs(RegistrationPairs& pairs, const MarkerSeries& series, std::size_t frame,
                   std::span<const Vec3> predicted_W) {
    if (predicted_W.size() != series.markers())
        throw std::invalid_argument("addFramePairs: " + std::to_string(predicted_W.size()) +
                                    " predictions for " + std::to_string(series.markers()) +
                                    " markers");
    if (frame >= series.frames())
        throw std::invalid_argument("addFramePairs: frame " + std::to_string(frame) + " of " +
                                    std::to_string(series.frames()));
    for (std::size_t k = 0; k < series.markers(); ++k) {
        const Vec3& p_T = series.at(frame, k);
        if (p_T.array().isNaN().any() || predicted_W[k].array().isNaN().any()) continue;
        pairs.x_T.push_back(p_T);
        pairs.x_W.push_back(predicted_W[k]);
        pairs.marker.push_back(k);
    }
}

RegistrationPairs fiducialPairs(const MarkerSeries& series, std::size_t frameBegin,
                                std::size_t frameEnd, const std::vector<Fiducial>& fiducials,
                                std::vector<std::string>* missing) {
    if (frameBegin > frameEnd || frameEnd > series.frames())
        throw std::invalid_argument("fiducialPairs: frames [" + std::to_string(frameBegin) +
                                    ", " + std::to_string(frameEnd) + ") outside the " +
                                    std::to_string(series.frames()) + " frames");
    RegistrationPairs pairs;
    for (const Fiducial& fiducial : fiducials) {
        const int k = series.find(fiducial.name);
        Vec3 sum = Vec3::Zero();
        std::size_t seen = 0;
        if (k >= 0) {
            for (std::size_t f = frameBegin; f < frameEnd; ++f) {
                const Vec3& p = series.at(f, static_cast<std::size_t>(k));
                if (p.array().isNaN().any()) continue;
                sum += p;
                ++seen;
            }
        }
        if (seen == 0) {
            if (missing) missing->push_back(fiducial.name);
            continue;
        }
        pairs.x_T.push_back(sum / static_cast<double>(seen));
        pairs.x_W.push_back(fiducial.p_W);
        pairs.marker.push_back(static_cast<std::size_t>(k));
    }
    return pairs;
}

std::vector<double> residualPerMarker(const RegistrationPairs& pairs,
                                      const Registration& registration, std::size_t markers) {
    if (registration.residuals.size() != pairs.size() || pairs.marker.size() != pairs.size())
        throw std::invalid_argument("residualPerMarker: " +
                                    std::to_string(registration.residuals.size()) +
                                    " residuals for " + std::to_string(pairs.size()) + " pairs");
    std::vector<double> sum(markers, 0.0);
    std::vector<std::size_t> count(markers, 0);
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        const std::size_t k = pairs.marker[i];
        if (k >= markers)
            throw std::invalid_argument("residualPerMarker: marker index " + std::to_string(k) +
                                        " of " + std::to_string(markers));
        const double r = registration.residuals[i];
        if (std::isnan(r)) continue;
        sum[k] += r * r;
        ++count[k];
    }
    std::vector<double> out(markers, kNaN);
    for (std::size_t k = 0; k < markers; ++k)
        if (count[k] > 0) out[k] = std::sqrt(sum[k] / static_cast<double>(count[k]));
    return out;
}

}  // namespace ctr
