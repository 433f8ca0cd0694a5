#pragma once
/// The estimator settings the operator edits (EstimatorSettingsWidget) and the settings file
/// stores (app/gui/gui_settings.h), as one plain value with its defaults and ranges. No Qt, so
/// that the settings reader (and its fuzz target) need no widgets.

#include "ctr/estimator.h"
#include "ctr/snapshot.h"

namespace ctr::ui {

struct EstimatorSettings {
    static constexpr int kMinLinks = 1;
    static constexpr int kMaxLinks = 1000;
    static constexpr int kMinOrder = 1;  ///< ctr::ButterworthDesign's range
    static constexpr int kMaxOrder = 8;
    static constexpr double kMinCutoffHz = 0.1;
    /// Below Nyquist at 8 kHz, the fastest source; a slower source caps the cutoff lower.
    static constexpr double kMaxCutoffHz = 4000.0;

    ctr::EstimatorOptions estimator;  ///< scheme (midpoint2 by default), links, gravity
    ctr::EstimatorModel model = ctr::EstimatorModel::Algorithm1;
    bool filterOn = true;
    int filterOrder = 5;           ///< kMinOrder..kMaxOrder; the paper used 5
    double filterCutoffHz = 30.0;  ///< Hz, kMinCutoffHz..kMaxCutoffHz and below half the sample rate

    bool operator==(const EstimatorSettings& o) const {
        return estimator.linksPerSegment == o.estimator.linksPerSegment &&
               estimator.scheme == o.estimator.scheme && estimator.gravity == o.estimator.gravity &&
               model == o.model && filterOn == o.filterOn && filterOrder == o.filterOrder &&
               filterCutoffHz == o.filterCutoffHz;
    }
    bool operator!=(const EstimatorSettings& o) const { return !(*this == o); }
};

}  // namespace ctr::ui
