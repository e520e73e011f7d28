// Conversions between OpenCV's cv::Mat (BGR order) and our RGB Image. Only for the
// *_opencv.cpp files, which are compiled when OpenCV videoio is linked in.
#pragma once

#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "tracker/core/image.h"

namespace exot {

// 8-bit gray, BGR or BGRA -> RGB; deeper samples are scaled to 8 bits first (16-bit keeps
// its high byte, as for PNG). `what` names the frame in the error message.
inline Image image_from_mat(const cv::Mat& m, const std::string& what) {
    if (m.empty() || m.dims != 2) throw std::runtime_error(what + ": empty frame");
    if (!frame_size_ok(m.cols, m.rows))
        throw std::runtime_error(what + ": frame is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                 ", more than the " + std::to_string(kMaxFramePixels) + " pixels a frame may have");
    cv::Mat m8 = m;
    if (m.depth() != CV_8U) m.convertTo(m8, CV_8U, m.depth() == CV_16U ? 1.0 / 256 : 1.0);
    PixelFormat fmt;
    switch (m8.channels()) {
        case 1: fmt = PixelFormat::GRAY8; break;
        case 3: fmt = PixelFormat::BGR8; break;
        case 4: fmt = PixelFormat::BGRA8; break;
        default: throw std::runtime_error(what + ": frame has " + std::to_string(m8.channels()) + " channels");
    }
    return image_from_pixels(m8.data, m8.cols, m8.rows, m8.step[0], fmt);
}

// RGB Image -> a new 8-bit BGR cv::Mat.
inline cv::Mat bgr_mat_from_image(const Image& im) {
    cv::Mat m(im.height, im.width, CV_8UC3);
    for (int y = 0; y < im.height; ++y) {
        const uint8_t* s = im.row(y);
        uint8_t* d = m.ptr<uint8_t>(y);
        for (int x = 0; x < im.width; ++x, s += 3, d += 3) {
            d[0] = s[2];
            d[1] = s[1];
            d[2] = s[0];
        }
    }
    return m;
}

}  // namespace exot
