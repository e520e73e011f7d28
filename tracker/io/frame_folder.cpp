#include "tracker/io/frame_folder.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace exot {

namespace {

bool ends_with_nocase(const std::string& s, const std::string& suffix) {
    if (s.size() < suffix.size()) return false;
    const size_t off = s.size() - suffix.size();
    for (size_t i = 0; i < suffix.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(s[off + i])) != suffix[i]) return false;
    return true;
}

}  // namespace

bool is_frame_file_name(const std::string& name) {
    return ends_with_nocase(name, ".png") || ends_with_nocase(name, ".jpg") || ends_with_nocase(name, ".jpeg");
}

std::vector<std::string> list_frames(const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(dir, ec);
    if (ec || !fs::exists(st)) throw std::runtime_error(dir + ": folder not found");
    if (!fs::is_directory(st)) throw std::runtime_error(dir + ": not a folder");

    std::vector<std::string> names;
    fs::directory_iterator it(dir, ec), end;
    if (ec) throw std::runtime_error(dir + ": cannot read folder (" + ec.message() + ")");
    for (; it != end; it.increment(ec)) {
        if (ec) throw std::runtime_error(dir + ": cannot read folder (" + ec.message() + ")");
        std::error_code fec;
        if (!it->is_regular_file(fec)) continue;  // follows symlinks; skips folders and devices
        const std::string name = it->path().filename().string();
        if (is_frame_file_name(name)) names.push_back(name);
    }
    if (names.empty()) throw std::runtime_error(dir + ": no PNG or JPEG frames in folder");
    std::sort(names.begin(), names.end());

    std::vector<std::string> paths;
    paths.reserve(names.size());
    const std::string prefix = (!dir.empty() && dir.back() == '/') ? dir : dir + "/";
    for (const auto& n : names) paths.push_back(prefix + n);
    return paths;
}

}  // namespace exot
