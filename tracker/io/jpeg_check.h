// A pre-check of JPEG data for a defect of the stb_image that Debian 12 ships (2.27): its
// Huffman table builder writes past a 257-entry array when a DHT segment declares more
// than 256 codes (later stb releases reject such tables). decode_image refuses those files
// before stb reads them.
#pragma once

#include <cstddef>
#include <cstdint>

namespace exot {

// True when `data` is a JPEG (starts with SOI, after any FF fill bytes) and one of the DHT segments stb would
// process declares more than 256 codes. Walks the markers as stb does: segments are skipped
// by their length, entropy-coded data up to the next marker (FF followed by anything but
// 00, FF or a restart marker).
bool jpeg_huffman_table_overflows(const uint8_t* data, size_t size);

}  // namespace exot
