#include "tracker/model/layer_store.h"

#include <cmath>

#include "weights_format/weights_file.h"

namespace exot {

const float* tensor_f32(const WeightsFile& f, const std::string& name, int64_t numel) {
    const TensorInfo& t = f.get(name);
    if (t.dtype != DType::F32 || t.numel() != numel)
        f.fail("tensor '" + name + "' has " + std::to_string(t.numel()) + " " + dtype_name(t.dtype) +
               " values, the model needs " + std::to_string(numel) + " f32");
    return t.f32();
}

std::vector<float> tensor_copy(const WeightsFile& f, const std::string& name, int64_t numel) {
    const float* p = tensor_f32(f, name, numel);
    return std::vector<float>(p, p + numel);
}

FoldedBatchNorm fold_batch_norm(const WeightsFile& f, const std::string& prefix, float eps) {
    const int64_t c = f.get(prefix + ".weight").numel();
    const float* w = tensor_f32(f, prefix + ".weight", c);
    const float* b = tensor_f32(f, prefix + ".bias", c);
    const float* rm = tensor_f32(f, prefix + ".running_mean", c);
    const float* rv = tensor_f32(f, prefix + ".running_var", c);
    FoldedBatchNorm bn;
    bn.scale.resize(static_cast<size_t>(c));
    bn.shift.resize(static_cast<size_t>(c));
    for (int64_t i = 0; i < c; ++i) {
        if (!(rv[i] + eps > 0)) f.fail("batch norm '" + prefix + "' has a negative running variance");
        // float32 as upstream: scale = w * rsqrt(var + eps), shift = b - mean * scale
        const float s = w[i] * (1.0f / std::sqrt(rv[i] + eps));
        bn.scale[static_cast<size_t>(i)] = s;
        bn.shift[static_cast<size_t>(i)] = b[i] - rm[i] * s;
    }
    return bn;
}

}  // namespace exot
