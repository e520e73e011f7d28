// Reading and patching the raw bytes of a .exot file (offsets of weights_format/FORMAT.md),
// for tests that feed the reader and the binary corrupted weights.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "weights_format/weights_file.h"

namespace exot_test::weights_bytes {

template <typename T>
T get(const std::vector<uint8_t>& b, size_t off) {
    T v;
    std::memcpy(&v, b.data() + off, sizeof v);
    return v;
}
template <typename T>
void put(std::vector<uint8_t>& b, size_t off, T v) {
    std::memcpy(b.data() + off, &v, sizeof v);
}

// Header fields: where the tensor table and the data start, how many tensors there are.
inline size_t table_off(const std::vector<uint8_t>& b) { return get<uint64_t>(b, 40); }
inline size_t data_off(const std::vector<uint8_t>& b) { return get<uint64_t>(b, 56); }
inline uint64_t tensor_count(const std::vector<uint8_t>& b) { return get<uint64_t>(b, 48); }
// The offset of tensor i's 128-byte table entry.
inline size_t entry(const std::vector<uint8_t>& b, size_t i) { return table_off(b) + 128 * i; }

// Recomputes the table checksum after an entry was patched.
inline void fix_table_crc(std::vector<uint8_t>& b) {
    put<uint32_t>(b, 76, exot::crc32(b.data() + table_off(b), tensor_count(b) * 128));
}

}  // namespace exot_test::weights_bytes
