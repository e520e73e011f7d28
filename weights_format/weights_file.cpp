// Reading and validating a .exot file. The file is read once into a private, 64-byte aligned
// buffer: after the constructor nothing depends on the file, so replacing, truncating or
// editing it while a tracker runs changes nothing (a shared mapping would give SIGBUS or
// silently changed weights). Every read of the buffer below is preceded by a bounds check
// against the file size, so a corrupt file can only produce an error message.
#include "weights_format/weights_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace exot {
namespace {

constexpr char kMagic[8] = {'E', 'X', 'O', 'T', 'W', 'T', 'S', '\0'};
constexpr uint32_t kVersion = 1;
constexpr uint64_t kHeaderSize = 128;
constexpr uint64_t kEntrySize = 128;
constexpr uint64_t kNameBytes = 80;
constexpr uint64_t kMaxTensors = 100000;
constexpr uint64_t kAlign = 64;
constexpr size_t kHugePage = size_t(2) << 20;

template <typename T>
T load(const uint8_t* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// a + b <= limit without overflow.
bool fits(uint64_t a, uint64_t b, uint64_t limit) { return a <= limit && b <= limit - a; }

std::string fmt_u64(uint64_t v) { return std::to_string(v); }

}  // namespace

const char* dtype_name(DType t) {
    switch (t) {
        case DType::F32: return "f32";
        case DType::I64: return "i64";
        case DType::BF16: return "bf16";
    }
    return "?";
}

size_t dtype_size(DType t) {
    switch (t) {
        case DType::F32: return 4;
        case DType::I64: return 8;
        case DType::BF16: return 2;
    }
    return 0;
}

int64_t TensorInfo::numel() const {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return n;
}

void WeightsFile::fail(const std::string& what) const { throw WeightsError(path_ + ": " + what); }

WeightsFile::WeightsFile(const std::string& path, const WeightsVerifyOptions& opt) : path_(path) {
    // O_NONBLOCK: opening a FIFO must not wait for a writer (it is then refused as not regular).
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) fail(std::string("cannot open: ") + std::strerror(errno));
    struct stat st;
    if (::fstat(fd, &st) != 0) {
        const int e = errno;
        ::close(fd);
        fail(std::string("cannot stat: ") + std::strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
        ::close(fd);
        fail("not a regular file");
    }
    size_ = static_cast<uint64_t>(st.st_size);
    if (size_ == 0) {
        ::close(fd);
        fail("file is empty");
    }
    if (size_ > std::numeric_limits<size_t>::max() - kAlign) {
        ::close(fd);
        fail("file too large");
    }
    // Tensors are 64-byte aligned relative to the start, so the buffer must be too; a large
    // file gets 2 MiB alignment and huge pages where the kernel offers them (a fraction of the
    // page faults of filling 4 KiB pages).
    const size_t align = size_ >= kHugePage ? kHugePage : kAlign;
    const size_t padded = (size_ + align - 1) / align * align;
    uint8_t* buf = static_cast<uint8_t*>(std::aligned_alloc(align, padded));
    if (!buf) {
        ::close(fd);
        fail("cannot allocate " + fmt_u64(size_) + " bytes");
    }
    if (align == kHugePage) ::madvise(buf, padded, MADV_HUGEPAGE);  // advice only: failure is harmless
    map_ = buf;
    size_t got = 0;
    int err = 0;
    while (got < size_) {
        const ssize_t n = ::read(fd, buf + got, size_ - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) err = errno;
        if (n <= 0) break;
        got += static_cast<size_t>(n);
    }
    // A byte past the size stat gave: the file grew while it was read.
    uint8_t extra;
    const bool grew = err == 0 && got == size_ && ::read(fd, &extra, 1) > 0;
    ::close(fd);
    if (err != 0 || got != size_ || grew) {
        release();
        if (err != 0) fail(std::string("read error: ") + std::strerror(err));
        fail("the file changed size while it was read (" + fmt_u64(size_) + " bytes at the start)");
    }
    try {
        validate(opt);
    } catch (...) {
        release();
        throw;
    }
}

WeightsFile::WeightsFile(const void* bytes, size_t size, const std::string& name, const WeightsVerifyOptions& opt)
    : path_(name) {
    if (size == 0 || !bytes) fail("file is empty");
    size_ = size;
    // Tensors are 64-byte aligned relative to the start, so the copy must be too.
    const size_t padded = (size + kAlign - 1) / kAlign * kAlign;
    void* copy = std::aligned_alloc(kAlign, padded);
    if (!copy) fail("cannot allocate " + fmt_u64(size) + " bytes");
    std::memcpy(copy, bytes, size);
    map_ = static_cast<const uint8_t*>(copy);
    try {
        validate(opt);
    } catch (...) {
        release();
        throw;
    }
}

void WeightsFile::release() {
    if (!map_) return;
    std::free(const_cast<uint8_t*>(map_));
    map_ = nullptr;
}

WeightsFile::~WeightsFile() { release(); }

const TensorInfo* WeightsFile::find(const std::string& name) const {
    auto it = by_name_.find(name);
    return it == by_name_.end() ? nullptr : &tensors_[it->second];
}

const TensorInfo& WeightsFile::get(const std::string& name) const {
    const TensorInfo* t = find(name);
    if (!t) fail("tensor '" + name + "' is missing");
    return *t;
}

void WeightsFile::validate(const WeightsVerifyOptions& opt) {
    if (size_ < kHeaderSize)
        fail("truncated: " + fmt_u64(size_) + " bytes, smaller than the " + fmt_u64(kHeaderSize) + "-byte header");
    if (std::memcmp(map_, kMagic, sizeof kMagic) != 0) fail("bad magic: not an .exot weights file");
    version_ = load<uint32_t>(map_ + 8);
    if (version_ != kVersion)
        fail("unsupported version " + std::to_string(version_) + " (this reader knows version " +
             std::to_string(kVersion) + ")");
    if (load<uint32_t>(map_ + 12) != kHeaderSize) fail("bad header size " + std::to_string(load<uint32_t>(map_ + 12)));
    const uint64_t file_size = load<uint64_t>(map_ + 16);
    const uint64_t cfg_off = load<uint64_t>(map_ + 24), cfg_size = load<uint64_t>(map_ + 32);
    const uint64_t tab_off = load<uint64_t>(map_ + 40), count = load<uint64_t>(map_ + 48);
    const uint64_t data_off = load<uint64_t>(map_ + 56), data_size = load<uint64_t>(map_ + 64);
    const uint32_t cfg_crc = load<uint32_t>(map_ + 72), tab_crc = load<uint32_t>(map_ + 76);

    if (file_size != size_)
        fail("truncated or padded: header says " + fmt_u64(file_size) + " bytes, file has " + fmt_u64(size_));
    if (cfg_off < kHeaderSize || !fits(cfg_off, cfg_size, size_))
        fail("config section [" + fmt_u64(cfg_off) + ", +" + fmt_u64(cfg_size) + ") lies outside the file");
    if (count == 0 || count > kMaxTensors) fail("implausible tensor count " + fmt_u64(count));
    if (tab_off < kHeaderSize || !fits(tab_off, count * kEntrySize, size_))
        fail("tensor table (" + fmt_u64(count) + " entries at " + fmt_u64(tab_off) + ") lies outside the file");
    if (data_off % kAlign != 0) fail("data offset " + fmt_u64(data_off) + " is not 64-byte aligned");
    if (data_off < kHeaderSize || !fits(data_off, data_size, size_))
        fail("data section [" + fmt_u64(data_off) + ", +" + fmt_u64(data_size) + ") lies outside the file");
    for (uint64_t i = 80; i < kHeaderSize; ++i)
        if (map_[i] != 0) fail("reserved header byte " + fmt_u64(i) + " is not zero");
    if (crc32(map_ + cfg_off, cfg_size) != cfg_crc) fail("config checksum mismatch (corrupt config section)");
    if (crc32(map_ + tab_off, count * kEntrySize) != tab_crc) fail("tensor table checksum mismatch (corrupt table)");

    config_ = parse_config(std::string(reinterpret_cast<const char*>(map_ + cfg_off), cfg_size), path_);

    const uint8_t* data = map_ + data_off;
    tensors_.reserve(count);
    for (uint64_t i = 0; i < count; ++i) {
        const uint8_t* e = map_ + tab_off + i * kEntrySize;
        TensorInfo t;
        const void* nul = std::memchr(e, '\0', kNameBytes);
        if (!nul) fail("tensor #" + fmt_u64(i) + ": name is not NUL-terminated");
        // The name's padding is zero, as FORMAT.md says: bytes after the first NUL are not a second name.
        for (const uint8_t* b = static_cast<const uint8_t*>(nul); b < e + kNameBytes; ++b)
            if (*b != 0) fail("tensor #" + fmt_u64(i) + ": name padding is not zero");
        t.name.assign(reinterpret_cast<const char*>(e), static_cast<const uint8_t*>(nul) - e);
        const std::string who = "tensor '" + t.name + "'";
        if (t.name.empty()) fail("tensor #" + fmt_u64(i) + ": empty name");
        // Names end up in one-line messages and terminals: no control characters.
        for (unsigned char ch : t.name)
            if (ch < 0x20 || ch == 0x7f) fail("tensor #" + fmt_u64(i) + ": name has a control character");
        const uint32_t dt = load<uint32_t>(e + 80), ndim = load<uint32_t>(e + 84);
        if (dt > 2) fail(who + ": unknown dtype " + std::to_string(dt));
        t.dtype = static_cast<DType>(dt);
        if (ndim > 4) fail(who + ": rank " + std::to_string(ndim) + " > 4");
        uint64_t numel = 1;
        for (uint32_t d = 0; d < 4; ++d) {
            const uint32_t v = load<uint32_t>(e + 88 + 4 * d);
            if (d < ndim) {
                if (v == 0) fail(who + ": dimension " + std::to_string(d) + " is 0");
                // numel <= size_ before this product, so checking first keeps it from overflowing.
                if (v > size_ / numel) fail(who + ": shape is larger than the file");
                numel *= v;
                t.shape.push_back(v);
            } else if (v != 0) {
                fail(who + ": unused dimension " + std::to_string(d) + " is not 0");
            }
        }
        t.offset = load<uint64_t>(e + 104);
        t.nbytes = load<uint64_t>(e + 112);
        t.crc32 = load<uint32_t>(e + 120);
        if (load<uint32_t>(e + 124) != 0) fail(who + ": reserved field is not zero");
        if (t.nbytes != numel * dtype_size(t.dtype))
            fail(who + ": byte size " + fmt_u64(t.nbytes) + " does not match shape " + std::to_string(numel) +
                 " x " + dtype_name(t.dtype));
        if (t.offset % kAlign != 0) fail(who + ": offset " + fmt_u64(t.offset) + " is not 64-byte aligned");
        if (!fits(t.offset, t.nbytes, data_size))
            fail(who + ": data [" + fmt_u64(t.offset) + ", +" + fmt_u64(t.nbytes) + ") lies past the end of the data section");
        if (by_name_.count(t.name)) fail(who + ": appears twice");
        t.data = data + t.offset;
        by_name_[t.name] = tensors_.size();
        tensors_.push_back(std::move(t));
    }

    // No two tensors share bytes.
    std::vector<const TensorInfo*> order;
    for (const TensorInfo& t : tensors_) order.push_back(&t);
    std::sort(order.begin(), order.end(), [](const TensorInfo* a, const TensorInfo* b) { return a->offset < b->offset; });
    for (size_t i = 1; i < order.size(); ++i)
        if (order[i - 1]->offset + order[i - 1]->nbytes > order[i]->offset)
            fail("tensors '" + order[i - 1]->name + "' and '" + order[i]->name + "' overlap");

    for (const TensorInfo& t : tensors_) {
        if (opt.checksums && crc32(t.data, t.nbytes) != t.crc32)
            fail("tensor '" + t.name + "': checksum mismatch (corrupt data)");
        if (opt.finite && t.dtype == DType::F32) {
            const float* f = t.f32();
            for (int64_t j = 0, n = t.numel(); j < n; ++j)
                if (!std::isfinite(f[j]))
                    fail("tensor '" + t.name + "': non-finite value " + (std::isnan(f[j]) ? "NaN" : "Inf") +
                         " at element " + std::to_string(j));
        }
    }
}

}  // namespace exot
