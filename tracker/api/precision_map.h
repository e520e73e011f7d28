// The public api::Precision and the model's exot::Precision (tracker/model/precision.h) name the
// same modes; these map one to the other (for the API and in-tree callers such as the bench).
#pragma once

#include <exot/exot.h>

#include "tracker/model/precision.h"

namespace exot {
namespace api {

inline exot::Precision internal_precision(Precision p) {
    switch (p) {
        case Precision::BF16: return exot::Precision::BF16;
        case Precision::FP32_FAST: return exot::Precision::FP32_FAST;
        case Precision::BF16_FAST: return exot::Precision::BF16_FAST;
        case Precision::INT8: return exot::Precision::INT8;
        case Precision::FP32: break;
    }
    return exot::Precision::FP32;
}

inline Precision api_precision(exot::Precision p) {
    switch (p) {
        case exot::Precision::BF16: return Precision::BF16;
        case exot::Precision::FP32_FAST: return Precision::FP32_FAST;
        case exot::Precision::BF16_FAST: return Precision::BF16_FAST;
        case exot::Precision::INT8: return Precision::INT8;
        case exot::Precision::FP32: break;
    }
    return Precision::FP32;
}

}  // namespace api
}  // namespace exot
