#include "ctr/snapshot.h"

#include <algorithm>

namespace ctr {

const char* toString(EstimatorModel model) {
    switch (model) {
        case EstimatorModel::Algorithm1: return "algorithm1";
        case EstimatorModel::Cosserat: return "cosserat";
        case EstimatorModel::Both: return "both";
    }
    return "unknown";
}

void reserveBackbone(Backbone& b, int n) {
    const auto size = static_cast<std::size_t>(n);
    b.s.resize(size);
    b.p_B.resize(size);
    b.R_B.resize(size);
    b.segment.resize(size);
    b.count = 0;
}

void Snapshot::reserve(int joints) {
    for (Backbone* b : {&estimate, &cosserat, &truth}) reserveBackbone(*b, joints);
}

void copyBackbone(const Backbone& src, Backbone& dst) noexcept {
    // Only as many points as dst was reserved for: the real-time path never grows it.
    const int n = std::min<int>(src.count, static_cast<int>(dst.p_B.size()));
    std::copy_n(src.s.begin(), n, dst.s.begin());
    std::copy_n(src.p_B.begin(), n, dst.p_B.begin());
    std::copy_n(src.R_B.begin(), n, dst.R_B.begin());
    std::copy_n(src.segment.begin(), n, dst.segment.begin());
    dst.count = n;
}

}  // namespace ctr
