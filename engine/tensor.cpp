#include "engine/tensor.h"

#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>

namespace exot {

void AlignedFree::operator()(void* p) const { std::free(p); }

AlignedPtr aligned_alloc_floats(size_t count) {
    size_t bytes = count * sizeof(float);
    bytes = (bytes + kTensorAlign - 1) / kTensorAlign * kTensorAlign;
    if (bytes == 0) bytes = kTensorAlign;
    void* p = std::aligned_alloc(kTensorAlign, bytes);
    if (!p) throw std::bad_alloc();
    return AlignedPtr(static_cast<float*>(p));
}

int64_t Shape::numel() const {
    int64_t n = 1;
    for (int64_t d : dims_) n *= d;
    return n;
}

std::string Shape::str() const {
    std::string s;
    for (size_t i = 0; i < dims_.size(); ++i) {
        if (i) s += ",";
        s += std::to_string(dims_[i]);
    }
    return s.empty() ? "scalar" : s;
}

Tensor::Tensor(Shape shape) : shape_(std::move(shape)) {
    const int64_t n = shape_.numel();
    if (n < 0) throw std::invalid_argument("negative tensor size");
    owned_ = aligned_alloc_floats(static_cast<size_t>(n));
    data_ = owned_.get();
    std::memset(data_, 0, static_cast<size_t>(n) * sizeof(float));
}

Tensor Tensor::view(float* data, Shape shape) {
    Tensor t;
    t.data_ = data;
    t.shape_ = std::move(shape);
    return t;
}

Tensor Tensor::reshaped(Shape s) const {
    if (s.numel() != shape_.numel())
        throw std::invalid_argument("reshape " + shape_.str() + " -> " + s.str() + " changes the size");
    return view(const_cast<float*>(data_), std::move(s));
}

Tensor Tensor::clone() const {
    Tensor t(shape_);
    if (numel() > 0) std::memcpy(t.data_, data_, static_cast<size_t>(numel()) * sizeof(float));
    return t;
}

void Tensor::fill(float v) {
    for (int64_t i = 0; i < numel(); ++i) data_[i] = v;
}

}  // namespace exot
