#include "tracker/io/jpeg_check.h"

namespace exot {

namespace {

bool is_restart(uint8_t m) { return m >= 0xD0 && m <= 0xD7; }

}  // namespace

bool jpeg_huffman_table_overflows(const uint8_t* p, size_t n) {
    // stb takes any run of FF bytes followed by D8 as the start of a JPEG.
    size_t i = 0;
    while (i < n && p[i] == 0xFF) ++i;
    if (i == 0 || i >= n || p[i] != 0xD8) return false;
    ++i;
    // stb reads zeros past the end of the data.
    auto byte = [&](size_t k) -> unsigned { return k < n ? p[k] : 0u; };
    while (i < n) {
        if (p[i] != 0xFF) {  // padding between segments: stb skips it byte by byte
            ++i;
            continue;
        }
        while (i < n && p[i] == 0xFF) ++i;  // fill bytes
        if (i >= n) break;
        const uint8_t m = p[i++];
        if (m == 0xD9) break;                                      // EOI: stb stops here
        if (m == 0x00 || m == 0x01 || m == 0xD8 || is_restart(m)) continue;  // no length field
        const size_t len = (size_t(byte(i)) << 8) | byte(i + 1);  // includes its own two bytes
        if (m == 0xC4) {
            // As stb: tables follow one another while the segment has bytes left, each a
            // class/slot byte, 16 code counts, then that many symbols.
            long left = long(len) - 2;
            size_t t = i + 2;
            while (left > 0) {
                const unsigned q = byte(t);
                if ((q >> 4) > 1 || (q & 15) > 3) break;  // stb rejects the table
                unsigned codes = 0;
                for (size_t k = 1; k <= 16; ++k) codes += byte(t + k);
                if (codes > 256) return true;
                t += 17 + codes;
                left -= long(17 + codes);
            }
        }
        i += len;
        if (m == 0xDA) {  // start of scan: entropy-coded data up to the next marker
            while (i + 1 < n && !(p[i] == 0xFF && p[i + 1] != 0x00 && p[i + 1] != 0xFF && !is_restart(p[i + 1])))
                ++i;
        }
    }
    return false;
}

}  // namespace exot
