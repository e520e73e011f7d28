#include "tracker/eval/benchmark_layout.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "tracker/io/frame_folder.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool is_dir(const std::string& p) {
    std::error_code ec;
    return fs::is_directory(p, ec);
}

Sequence read_rmot_sequence(const std::string& dir, const std::string& name) {
    Sequence s;
    s.name = name;
    s.frames = list_frames(is_dir(dir + "/img") ? dir + "/img" : dir);
    const std::string gt =
        fs::exists(dir + "/groundtruth_rect.txt") ? dir + "/groundtruth_rect.txt" : dir + "/groundtruth.txt";
    s.ground_truth = read_ground_truth(gt);
    if (!s.ground_truth.empty() && s.ground_truth.size() + 1 == s.frames.size())
        s.ground_truth.insert(s.ground_truth.begin(), s.ground_truth.front());
    if (s.ground_truth.size() != s.frames.size())
        throw std::runtime_error(gt + ": " + std::to_string(s.ground_truth.size()) + " boxes for " +
                                 std::to_string(s.frames.size()) + " frames (one line per frame expected)");
    return s;
}

std::vector<Sequence> read_rmot_split(const std::string& root) {
    if (is_sequence_folder(root))
        return {read_rmot_sequence(root, fs::path(root).lexically_normal().filename().string())};
    std::vector<Sequence> out;
    for (const SequenceFolder& f : find_sequence_folders(root)) out.push_back(read_rmot_sequence(f.dir, f.name));
    if (out.empty())
        throw std::runtime_error(root +
                                 ": no sequence folders (a folder with groundtruth_rect.txt or groundtruth.txt) "
                                 "in it or one level below");
    return out;
}

}  // namespace

Benchmark parse_benchmark(const std::string& name) {
    const std::string n = lower(name);
    if (n == "trek150" || n == "trek-150") return Benchmark::Trek150;
    if (n == "rmot" || n == "rmot223" || n == "rmot-223") return Benchmark::Rmot223;
    throw std::invalid_argument("unknown dataset '" + name + "' (trek150 or rmot)");
}

const char* benchmark_name(Benchmark b) { return b == Benchmark::Trek150 ? "trek150" : "rmot"; }

std::vector<DatasetSplit> read_benchmark(Benchmark b, const std::string& root) {
    std::error_code ec;
    if (!fs::exists(root, ec)) throw std::runtime_error(root + ": folder not found");
    if (!is_dir(root)) throw std::runtime_error(root + ": not a folder");
    if (b == Benchmark::Trek150) return {DatasetSplit{"", root, read_dataset(root)}};

    std::vector<DatasetSplit> splits;
    if (!is_sequence_folder(root))
        for (const std::string& sub : sorted_subfolders(root))
            if (lower(sub) == "auto" || lower(sub) == "human")
                splits.push_back(DatasetSplit{sub, root + "/" + sub, {}});
    if (splits.empty()) splits.push_back(DatasetSplit{"", root, {}});
    for (DatasetSplit& s : splits) {
        if (is_dir(s.root + "/data_RGB")) s.root += "/data_RGB";
        s.sequences = read_rmot_split(s.root);
    }
    return splits;
}

}  // namespace exot
