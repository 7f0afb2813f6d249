#pragma once
// The float reference stages as pipeline stages, for mien-device's
// --landmarks dlib and --fit reference and for the tools that compare: dlib's
// predictor in place of the core's tracker, the Ceres direct fit (eq. 6) in
// place of the core's fixed-point fit. Part of the reference library (dlib,
// Ceres), which a device built without MIEN_DEVICE_REFERENCE leaves out.

#include <memory>
#include <string>
#include <vector>

#include "fit/candide_model.h"
#include "pipeline/stages.h"
#include "reference/direct_fit.h"

namespace mien::reference {

// dlib's 68-point predictor: from a detector's box (predict, re-box from the
// landmarks, predict again), then from the last frame's landmarks. A box
// under 16 px, less than half inside the frame, or whose grey levels vary
// less than minContrast (standard deviation) gives no face.
std::unique_ptr<pipeline::LandmarkStage> makeDlibStage(const std::string& modelPath,
                                                       double minContrast);

// The Ceres direct fit; its error is measured against the landmark box's
// diagonal; its AUs are not smoothed (the pipeline is told so by the app).
std::unique_ptr<pipeline::FitStage> makeReferenceFitStage(
    const fit::CandideModel& model, const fit::AuBasis& aus,
    const std::vector<fit::LandmarkVertex>& landmarkMap, Camera camera);

}  // namespace mien::reference
