// A camera read directly through the kernel's V4L2 interface: the static build's camera path
// (OpenCV videoio cannot be linked statically from Debian's packages). Streaming I/O with
// mmap'ed driver buffers; MJPEG frames decode with stb_image (decode_image), YUYV frames are
// converted here. Also the two pieces of camera-format handling, testable without a camera.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/select.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "tracker/io/frame_source.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/v4l2_frame_queue.h"

namespace exot {

namespace {

int xioctl(int fd, unsigned long request, void* arg) {
    int r;
    do r = ::ioctl(fd, request, arg);
    while (r == -1 && errno == EINTR);
    return r;
}

std::string fourcc_name(uint32_t f) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) s[size_t(i)] = static_cast<char>((f >> (8 * i)) & 0xff);
    return s;
}

class FdDevice : public V4l2Device {
public:
    explicit FdDevice(int fd) : fd_(fd) {}
    int wait(int timeout_ms) override {
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(fd_, &fds);
        timeval tv{timeout_ms / 1000, (timeout_ms % 1000) * 1000};
        return ::select(fd_ + 1, &fds, nullptr, nullptr, &tv);
    }
    int dequeue(v4l2_buffer& b) override { return xioctl(fd_, VIDIOC_DQBUF, &b); }
    int queue(v4l2_buffer& b) override { return xioctl(fd_, VIDIOC_QBUF, &b); }

private:
    int fd_;
};

class V4l2Camera : public FrameSource {
public:
    explicit V4l2Camera(const CameraOptions& o) : dev_(camera_device_path(o.device)), latest_(o.latest) {
        name_ = "camera " + o.device;
        fd_ = ::open(dev_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd_ < 0) {
            const int e = errno;
            std::string why = std::strerror(e);
            if (e == ENOENT) why = "no such device";
            if (e == EACCES) why = "permission denied (is the user in the 'video' group?)";
            if (e == EBUSY) why = "busy (another program is using the camera)";
            throw std::runtime_error(name_ + ": cannot open " + dev_ + ": " + why);
        }
        try {
            setup(o.width, o.height, o.fps);
        } catch (...) {
            release();
            throw;
        }
    }

    ~V4l2Camera() override { release(); }

    bool next(Image& out, std::string* name) override {
        const std::string label = name_ + "#" + std::to_string(count_);
        if (name) *name = label;
        ++count_;  // a bad frame keeps its number: the labels say which ones were lost
        FdDevice device(fd_);
        DequeuedBuffer got = dequeue_frame(device, latest_, 5000, label);
        dropped_ += got.dropped;
        v4l2_buffer& buf = got.buf;
        // Give the buffer back to the driver whatever happens to this frame.
        struct Requeue {
            int fd;
            v4l2_buffer* b;
            ~Requeue() { xioctl(fd, VIDIOC_QBUF, b); }
        } requeue{fd_, &buf};
        if (buf.index >= buffers_.size()) throw std::runtime_error(label + ": driver returned an unknown buffer");
        capture_time_ = buffer_capture_time(buf);
        const uint8_t* data = static_cast<const uint8_t*>(buffers_[buf.index].start);
        const size_t used = std::min<size_t>(buf.bytesused, buffers_[buf.index].length);
        if (buf.flags & V4L2_BUF_FLAG_ERROR) throw FrameReadError(label + ": the driver marked the frame corrupt");
        if (mjpeg_) {
            const std::vector<uint8_t> jpeg = jpeg_with_default_huffman(data, used);
            try {
                out = decode_image(jpeg.data(), jpeg.size(), label);
            } catch (const std::runtime_error& e) {
                throw FrameReadError(e.what());
            }
        } else {
            if (used < stride_ * size_t(height_))
                throw FrameReadError(label + ": short YUYV frame (" + std::to_string(used) + " bytes)");
            out.width = width_;
            out.height = height_;
            out.rgb.resize(size_t(width_) * height_ * 3);
            yuyv_to_rgb(data, width_, height_, stride_, out.rgb.data());
        }
        return true;
    }

    double capture_time() const override { return capture_time_; }
    long dropped() const override { return dropped_; }

    std::string describe() const override {
        std::string s = "camera " + dev_ + " (V4L2, " + (mjpeg_ ? "MJPEG " : "YUYV ") + std::to_string(width_) + "x" +
                        std::to_string(height_);
        if (fps_ > 0) {
            char f[32];
            std::snprintf(f, sizeof f, ", %.4g fps", fps_);
            s += f;
        }
        return s + (latest_ ? ", latest frame)" : ", every frame)");
    }

    bool live() const override { return true; }

private:
    struct Buffer {
        void* start = MAP_FAILED;
        size_t length = 0;
    };

    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error(what + " (" + dev_ + ": " + std::strerror(errno) + ")");
    }

    double fps() const override { return fps_; }

    void setup(int width, int height, double fps) {
        v4l2_capability cap{};
        if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) fail(name_ + ": not a V4L2 device");
        const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
        if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
            throw std::runtime_error(name_ + ": " + dev_ + " cannot capture video");
        if (!(caps & V4L2_CAP_STREAMING))
            throw std::runtime_error(name_ + ": " + dev_ + " has no streaming I/O");

        // MJPEG first (less USB bandwidth, decodes with stb_image), then uncompressed YUYV.
        v4l2_format fmt{};
        bool ok = false;
        for (uint32_t want : {uint32_t(V4L2_PIX_FMT_MJPEG), uint32_t(V4L2_PIX_FMT_JPEG), uint32_t(V4L2_PIX_FMT_YUYV)}) {
            fmt = v4l2_format{};
            fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            fmt.fmt.pix.width = static_cast<uint32_t>(width);
            fmt.fmt.pix.height = static_cast<uint32_t>(height);
            fmt.fmt.pix.pixelformat = want;
            fmt.fmt.pix.field = V4L2_FIELD_ANY;
            if (xioctl(fd_, VIDIOC_S_FMT, &fmt) == 0 && fmt.fmt.pix.pixelformat == want) {
                ok = true;
                break;
            }
        }
        if (!ok)
            throw std::runtime_error(name_ + ": " + dev_ +
                                     " offers neither MJPEG nor YUYV (it chose " +
                                     fourcc_name(fmt.fmt.pix.pixelformat) + ")");
        mjpeg_ = fmt.fmt.pix.pixelformat != V4L2_PIX_FMT_YUYV;
        width_ = static_cast<int>(fmt.fmt.pix.width);
        height_ = static_cast<int>(fmt.fmt.pix.height);
        stride_ = std::max<size_t>(fmt.fmt.pix.bytesperline, size_t(width_) * 2);
        if (width_ <= 0 || height_ <= 0 || (!mjpeg_ && width_ % 2))
            throw std::runtime_error(name_ + ": unusable frame size " +
                                     std::to_string(width_) + "x" + std::to_string(height_));

        // The frame rate: asked for when given, then read back (the driver rounds it).
        v4l2_streamparm parm{};
        parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (fps > 0 && xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
            parm.parm.capture.timeperframe.numerator = 1000;
            parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(fps * 1000 + 0.5);
            xioctl(fd_, VIDIOC_S_PARM, &parm);
        }
        if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator > 0)
            fps_ = double(parm.parm.capture.timeperframe.denominator) / parm.parm.capture.timeperframe.numerator;

        v4l2_requestbuffers req{};
        req.count = 4;
        req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        req.memory = V4L2_MEMORY_MMAP;
        if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0) fail(name_ + ": no mmap streaming");
        if (req.count < 2)
            throw std::runtime_error(name_ + ": driver granted too few buffers");
        buffers_.resize(req.count);
        for (uint32_t i = 0; i < req.count; ++i) {
            v4l2_buffer b{};
            b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            b.memory = V4L2_MEMORY_MMAP;
            b.index = i;
            if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) fail(name_ + ": cannot query buffer");
            buffers_[i].length = b.length;
            buffers_[i].start = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
            if (buffers_[i].start == MAP_FAILED) fail(name_ + ": cannot map buffer");
            if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) fail(name_ + ": cannot queue buffer");
        }
        v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) fail(name_ + ": cannot start streaming");
        streaming_ = true;
    }

    void release() {
        if (fd_ < 0) return;
        if (streaming_) {
            v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            xioctl(fd_, VIDIOC_STREAMOFF, &type);
        }
        for (Buffer& b : buffers_)
            if (b.start != MAP_FAILED) ::munmap(b.start, b.length);
        buffers_.clear();
        ::close(fd_);
        fd_ = -1;
    }

    std::string dev_, name_;
    bool latest_ = true;
    double fps_ = 0, capture_time_ = NAN;
    long dropped_ = 0;
    int fd_ = -1;
    bool mjpeg_ = true, streaming_ = false;
    int width_ = 0, height_ = 0;
    size_t stride_ = 0;
    std::vector<Buffer> buffers_;
    long count_ = 0;
};

uint8_t clamp_u8(int v) { return static_cast<uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v); }

// JPEG Annex K.3: the typical Huffman tables, as (class/id, 16 code-length counts, symbols).
const uint8_t kDcLumaBits[16] = {0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0};
const uint8_t kDcChromaBits[16] = {0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0};
const uint8_t kDcSymbols[12] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
const uint8_t kAcLumaBits[16] = {0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d};
const uint8_t kAcLumaSymbols[162] = {
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07, 0x22, 0x71,
    0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0, 0x24, 0x33, 0x62, 0x72,
    0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28, 0x29, 0x2a, 0x34, 0x35, 0x36, 0x37,
    0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59,
    0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83,
    0x84, 0x85, 0x86, 0x87, 0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3,
    0xa4, 0xa5, 0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3,
    0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8, 0xf9, 0xfa};
const uint8_t kAcChromaBits[16] = {0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77};
const uint8_t kAcChromaSymbols[162] = {
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71, 0x13, 0x22,
    0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33, 0x52, 0xf0, 0x15, 0x62, 0x72, 0xd1,
    0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18, 0x19, 0x1a, 0x26, 0x27, 0x28, 0x29, 0x2a, 0x35, 0x36,
    0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58,
    0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a,
    0x82, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a,
    0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba,
    0xc2, 0xc3, 0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda,
    0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8, 0xf9, 0xfa};

void append_table(std::vector<uint8_t>& seg, uint8_t class_id, const uint8_t* bits, const uint8_t* symbols, size_t n) {
    seg.push_back(class_id);
    seg.insert(seg.end(), bits, bits + 16);
    seg.insert(seg.end(), symbols, symbols + n);
}

std::vector<uint8_t> default_dht_segment() {
    std::vector<uint8_t> body;
    append_table(body, 0x00, kDcLumaBits, kDcSymbols, sizeof kDcSymbols);
    append_table(body, 0x10, kAcLumaBits, kAcLumaSymbols, sizeof kAcLumaSymbols);
    append_table(body, 0x01, kDcChromaBits, kDcSymbols, sizeof kDcSymbols);
    append_table(body, 0x11, kAcChromaBits, kAcChromaSymbols, sizeof kAcChromaSymbols);
    const size_t len = body.size() + 2;
    std::vector<uint8_t> seg = {0xff, 0xc4, uint8_t(len >> 8), uint8_t(len & 0xff)};
    seg.insert(seg.end(), body.begin(), body.end());
    return seg;
}

}  // namespace

std::unique_ptr<FrameSource> open_v4l2_camera(const CameraOptions& options) {
    return std::make_unique<V4l2Camera>(options);
}

void yuyv_to_rgb(const uint8_t* yuyv, int width, int height, size_t stride, uint8_t* rgb) {
    // BT.601 limited range in 20-bit fixed point: 1.164 (Y-16), 1.596 V, -0.813 V, -0.391 U, 2.018 U.
    constexpr int kY = 1220542, kVR = 1673527, kVG = -852492, kUG = -409993, kUB = 2116026, kShift = 20;
    constexpr int kHalf = 1 << (kShift - 1);
    for (int y = 0; y < height; ++y) {
        const uint8_t* s = yuyv + size_t(y) * stride;
        uint8_t* d = rgb + size_t(y) * width * 3;
        for (int x = 0; x + 1 < width; x += 2, s += 4, d += 6) {
            const int u = s[1] - 128, v = s[3] - 128;
            const int r = kHalf + kVR * v, g = kHalf + kVG * v + kUG * u, b = kHalf + kUB * u;
            for (int k = 0; k < 2; ++k) {
                const int luma = std::max(0, s[2 * k] - 16) * kY;
                d[3 * k + 0] = clamp_u8((luma + r) >> kShift);
                d[3 * k + 1] = clamp_u8((luma + g) >> kShift);
                d[3 * k + 2] = clamp_u8((luma + b) >> kShift);
            }
        }
    }
}

std::vector<uint8_t> jpeg_with_default_huffman(const uint8_t* data, size_t size) {
    std::vector<uint8_t> in(data, data + size);
    if (size < 4 || data[0] != 0xff || data[1] != 0xd8) return in;  // not a JPEG: let the decoder say so
    // Walk the header segments up to the first SOS; stop quietly on anything malformed.
    size_t p = 2;
    while (p + 4 <= size) {
        if (data[p] != 0xff) return in;
        const uint8_t marker = data[p + 1];
        if (marker == 0xff) {  // fill byte
            ++p;
            continue;
        }
        if (marker == 0xc4) return in;  // has its own tables
        if (marker == 0xda) {
            std::vector<uint8_t> out(data, data + p);
            const std::vector<uint8_t> dht = default_dht_segment();
            out.insert(out.end(), dht.begin(), dht.end());
            out.insert(out.end(), data + p, data + size);
            return out;
        }
        if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd8)) {  // no length field
            p += 2;
            continue;
        }
        const size_t len = (size_t(data[p + 2]) << 8) | data[p + 3];
        if (len < 2) return in;
        p += 2 + len;
    }
    return in;
}

}  // namespace exot
