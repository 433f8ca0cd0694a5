#include "ctr/status.h"

namespace ctr {

const char* statusWord(EstimateStatus status) noexcept {
    switch (status) {
        case EstimateStatus::Ok: return "ok";
        case EstimateStatus::NonFiniteWrench: return "non_finite";
        case EstimateStatus::InvalidConfiguration: return "invalid_configuration";
        case EstimateStatus::Outlier: return "outlier";
        case EstimateStatus::Saturated: return "saturated";
        case EstimateStatus::BeyondStrain: return "beyond_strain";
        case EstimateStatus::BeyondLinkBound: return "beyond_link_bound";
        case EstimateStatus::NotConverged: return "not_converged";
        case EstimateStatus::Unresolved: return "unresolved";
        case EstimateStatus::NearSingular: return "near_singular";
        case EstimateStatus::NonFiniteResult: return "non_finite_result";
        case EstimateStatus::Stale: return "stale";
        case EstimateStatus::DeviceError: return "device_error";
    }
    return "unknown";
}

const char* toString(EstimateStatus status) noexcept {
    switch (status) {
        case EstimateStatus::Ok: return "ok";
        case EstimateStatus::NonFiniteWrench: return "input is not finite (NaN or infinity)";
        case EstimateStatus::InvalidConfiguration: return "invalid tube configuration";
        case EstimateStatus::Outlier: return "outlier in the wrench stream";
        case EstimateStatus::Saturated: return "beyond the sensor's full scale";
        case EstimateStatus::BeyondStrain: return "beyond a tube's strain limit";
        case EstimateStatus::BeyondLinkBound: return "beyond the turn-per-link bound";
        case EstimateStatus::NotConverged: return "Cosserat solve did not converge";
        case EstimateStatus::Unresolved: return "Cosserat solution not resolved";
        case EstimateStatus::NearSingular: return "near-singular (several equilibria?)";
        case EstimateStatus::NonFiniteResult: return "estimate is not finite";
        case EstimateStatus::Stale: return "inputs are stale";
        case EstimateStatus::DeviceError: return "the device flagged the sample as bad";
    }
    return "unknown";
}

bool parseStatusWord(std::string_view word, EstimateStatus& out) noexcept {
    for (int i = 0; i < kEstimateStatusCount; ++i) {
        const auto s = static_cast<EstimateStatus>(i);
        if (word == statusWord(s)) {
            out = s;
            return true;
        }
    }
    return false;
}

}  // namespace ctr
