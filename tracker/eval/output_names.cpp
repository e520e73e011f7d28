#include "tracker/eval/output_names.h"

#include <filesystem>
#include <map>
#include <stdexcept>

#include "tracker/eval/eval_files.h"

namespace exot {
namespace fs = std::filesystem;

std::vector<OutputFile> eval_output_files(const std::vector<SequenceJob>& jobs, const std::string& out,
                                          const std::string& json_path) {
    std::vector<OutputFile> files;
    auto add = [&](const std::string& path, const std::string& owner) {
        files.push_back({fs::path(path).lexically_normal().string(), owner});
    };
    for (const SequenceJob& j : jobs) {
        for (const Sequence* s : j.sequences) {
            const std::string who = "sequence '" + s->name + "'";
            add(run_boxes_path(j.out, s->name), who);
            add(run_scores_path(j.out, s->name), who);
            add(run_times_path(j.out, s->name), who);
            add(j.out + "/plots/" + s->name + "_exit.png", who);
            add(j.out + "/plots/" + s->name + "_success.png", who);
        }
        add(j.out + "/summary.txt", "the summary");
        add(j.out + "/plots/success.png", "the summary's success plot");
    }
    add(out + "/summary.txt", "the summary");
    add(out + "/.progress", "the progress folder of --jobs");
    if (!json_path.empty()) add(json_path, "--json");
    return files;
}

void check_output_names(const std::vector<OutputFile>& files) {
    std::map<std::string, const OutputFile*> by_path;
    for (const OutputFile& f : files) {
        auto [it, inserted] = by_path.emplace(f.path, &f);
        // The same owner naming a path twice (the one-split summary) is no collision.
        if (!inserted && it->second->owner != f.owner)
            throw std::invalid_argument(it->second->owner + " and " + f.owner + " would both write " + f.path +
                                        ": rename one of them");
    }
    for (const OutputFile& f : files)
        for (fs::path p = fs::path(f.path).parent_path(); !p.empty() && p != p.root_path(); p = p.parent_path()) {
            auto it = by_path.find(p.string());
            if (it != by_path.end())
                throw std::invalid_argument(it->second->owner + " writes the file " + p.string() + ", which " +
                                            f.owner + " needs as a folder: rename one of them");
        }
}

}  // namespace exot
