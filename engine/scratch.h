// A grows-only scratch buffer, meant to be held thread_local: each pool worker (they live as
// long as the program) keeps its own, so a kernel's per-task staging allocates only while the
// first frames grow it and never after.
#pragma once

#include <cstddef>

#include "engine/tensor.h"

namespace exot {

class ScratchBuffer {
public:
    // At least `count` elements of T, 64-byte aligned; the contents are not kept when it grows.
    template <typename T>
    T* get(size_t count) {
        const size_t floats = (count * sizeof(T) + sizeof(float) - 1) / sizeof(float);
        if (floats > capacity_) {
            buf_ = aligned_alloc_floats(floats);
            capacity_ = floats;
        }
        return reinterpret_cast<T*>(buf_.get());
    }

private:
    AlignedPtr buf_;
    size_t capacity_ = 0;   // in floats
};

}  // namespace exot
