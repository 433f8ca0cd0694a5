#pragma once
/// When a recorded tare applies: the one rule of replay (the estimator worker) and
/// re-estimation (core/src/reestimate.cpp).
///
/// A tare event's t is the time of the sample the tare was computed on; that sample was still
/// conditioned with the old tare (SamplePipeline::condition applies a finished tare after the
/// sample), so the tare is in force for the samples after t, until the next one.

#include "ctr/session.h"

namespace ctr::session {

inline bool tareInForce(const RecordedTare& tare, double t) noexcept { return tare.t < t; }

}  // namespace ctr::session
