#include "tracker/eval/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "tracker/io/frame_folder.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

bool is_dir(const std::string& p) {
    std::error_code ec;
    return fs::is_directory(p, ec);
}

bool is_file(const std::string& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec);
}

void require_folder(const std::string& dir) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) throw std::runtime_error(dir + ": folder not found");
    if (!fs::is_directory(dir, ec)) throw std::runtime_error(dir + ": not a folder");
}

std::string ground_truth_path(const std::string& dir) {
    for (const char* name : {"groundtruth_rect.txt", "groundtruth.txt"})
        if (is_file(dir + "/" + name)) return dir + "/" + name;
    return "";
}


bool is_separator(char c) { return c == ',' || c == ' ' || c == '\t' || c == '\r'; }

}  // namespace

std::vector<std::string> sorted_subfolders(const std::string& dir) {
    std::vector<std::string> names;
    std::error_code ec;
    fs::directory_iterator it(dir, ec), end;
    if (ec) throw std::runtime_error(dir + ": cannot read folder (" + ec.message() + ")");
    for (; it != end; it.increment(ec)) {
        if (ec) throw std::runtime_error(dir + ": cannot read folder (" + ec.message() + ")");
        std::error_code dec;
        if (it->is_directory(dec)) names.push_back(it->path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
}

std::vector<SequenceFolder> find_sequence_folders(const std::string& root) {
    std::vector<SequenceFolder> out;
    for (const std::string& sub : sorted_subfolders(root)) {
        const std::string dir = root + "/" + sub;
        if (is_sequence_folder(dir)) {
            out.push_back({dir, sub});
            continue;
        }
        for (const std::string& sub2 : sorted_subfolders(dir))
            if (is_sequence_folder(dir + "/" + sub2)) out.push_back({dir + "/" + sub2, sub + "/" + sub2});
    }
    return out;
}

size_t Sequence::first_present() const {
    for (size_t i = 0; i < ground_truth.size(); ++i)
        if (box_present(ground_truth[i])) return i;
    return ground_truth.size();
}

std::vector<Box> read_ground_truth(const std::string& path) {
    std::istringstream f(read_text_file(path, "the ground-truth file"));
    std::vector<std::string> lines;
    for (std::string l; std::getline(f, l);) lines.push_back(l);
    auto blank = [](const std::string& s) { return std::all_of(s.begin(), s.end(), is_separator); };
    while (!lines.empty() && blank(lines.back())) lines.pop_back();

    std::vector<Box> boxes;
    boxes.reserve(lines.size());
    for (size_t n = 0; n < lines.size(); ++n) {
        const std::string& s = lines[n];
        double v[4];
        int count = 0;
        size_t i = 0;
        bool ok = true;
        while (ok) {
            while (i < s.size() && is_separator(s[i])) ++i;
            if (i == s.size()) break;
            size_t j = i;
            while (j < s.size() && !is_separator(s[j])) ++j;
            const std::string tok = s.substr(i, j - i);
            char* end = nullptr;
            const double x = std::strtod(tok.c_str(), &end);
            if (*end != '\0' || count == 4) {
                ok = false;
                break;
            }
            v[count++] = x;
            i = j;
        }
        if (!ok || count != 4)
            throw std::runtime_error(path + ":" + std::to_string(n + 1) + ": expected 4 numbers x,y,w,h, got '" + s + "'");
        boxes.push_back(Box{v[0], v[1], v[2], v[3]});
    }
    return boxes;
}

bool is_sequence_folder(const std::string& dir) { return is_dir(dir) && !ground_truth_path(dir).empty(); }

std::vector<Box> read_ground_truth_beside(const std::string& dir) {
    if (dir.empty()) return {};
    const std::string gt = ground_truth_path(dir);
    return gt.empty() ? std::vector<Box>{} : read_ground_truth(gt);
}

Sequence read_sequence(const std::string& dir, const std::string& name) {
    require_folder(dir);
    const std::string gt = ground_truth_path(dir);
    if (gt.empty()) throw std::runtime_error(dir + ": no groundtruth_rect.txt or groundtruth.txt");
    Sequence s;
    s.name = name.empty() ? fs::path(dir).lexically_normal().filename().string() : name;
    if (s.name.empty()) s.name = fs::path(dir).lexically_normal().parent_path().filename().string();
    s.frames = list_frames(is_dir(dir + "/img") ? dir + "/img" : dir);
    s.ground_truth = read_ground_truth(gt);
    if (s.ground_truth.size() != s.frames.size())
        throw std::runtime_error(gt + ": " + std::to_string(s.ground_truth.size()) + " boxes for " +
                                 std::to_string(s.frames.size()) + " frames (one line per frame expected)");
    return s;
}

std::vector<Sequence> read_trek150(const std::string& root) {
    require_folder(root);
    std::vector<Sequence> out;
    for (const SequenceFolder& f : find_sequence_folders(root)) out.push_back(read_sequence(f.dir, f.name));
    if (out.empty())
        throw std::runtime_error(root + ": no sequence folders (a folder with groundtruth_rect.txt or groundtruth.txt) "
                                        "in it or one level below");
    return out;
}

std::vector<Sequence> read_dataset(const std::string& path) {
    require_folder(path);
    if (is_sequence_folder(path)) return {read_sequence(path)};
    return read_trek150(path);
}

}  // namespace exot
