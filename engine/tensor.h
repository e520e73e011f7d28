// Tensor: a shape over float storage that is either owned (64-byte aligned) or a view.
//
// Activations are laid out channel-last (NHWC with N = 1, i.e. [H, W, C] or [tokens, C]):
// 1x1 convolutions and linear layers are then plain row-major GEMMs over pixels/tokens.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

namespace exot {

constexpr size_t kTensorAlign = 64;

// Frees with std::free; the pointer is aligned to kTensorAlign.
struct AlignedFree {
    void operator()(void* p) const;
};
using AlignedPtr = std::unique_ptr<float, AlignedFree>;
AlignedPtr aligned_alloc_floats(size_t count);

class Shape {
public:
    Shape() = default;
    Shape(std::initializer_list<int64_t> dims) : dims_(dims) {}
    explicit Shape(std::vector<int64_t> dims) : dims_(std::move(dims)) {}
    int rank() const { return static_cast<int>(dims_.size()); }
    int64_t operator[](int i) const { return dims_[static_cast<size_t>(i)]; }
    int64_t numel() const;
    const std::vector<int64_t>& dims() const { return dims_; }
    bool operator==(const Shape& o) const { return dims_ == o.dims_; }
    bool operator!=(const Shape& o) const { return dims_ != o.dims_; }
    std::string str() const;   // "1,3,320,320"

private:
    std::vector<int64_t> dims_;
};

class Tensor {
public:
    Tensor() = default;
    // Owned, zero-filled.
    explicit Tensor(Shape shape);
    // Non-owning view over external memory (caller keeps it alive).
    static Tensor view(float* data, Shape shape);

    float* data() { return data_; }
    const float* data() const { return data_; }
    const Shape& shape() const { return shape_; }
    int64_t numel() const { return shape_.numel(); }
    int64_t dim(int i) const { return shape_[i]; }
    bool empty() const { return data_ == nullptr; }
    bool owns() const { return static_cast<bool>(owned_); }

    // Same memory, new shape of the same element count.
    Tensor reshaped(Shape s) const;
    Tensor clone() const;
    void fill(float v);

private:
    AlignedPtr owned_;
    float* data_ = nullptr;
    Shape shape_;
};

}  // namespace exot
