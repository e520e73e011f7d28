#include "tracker/io/output_paths.h"

#include <sys/stat.h>

#include <filesystem>
#include <stdexcept>

namespace exot {

bool same_path(const std::string& a, const std::string& b) {
    if (a.empty() || b.empty()) return false;
    namespace fs = std::filesystem;
    if (fs::path(a).lexically_normal() == fs::path(b).lexically_normal()) return true;
    struct stat sa, sb;
    return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
}

void refuse_outputs_over_inputs(const NamedPaths& outputs, const NamedPaths& inputs) {
    for (size_t i = 0; i < outputs.size(); ++i) {
        const auto& [flag, path] = outputs[i];
        if (path.empty()) continue;
        for (const auto& [in_flag, in_path] : inputs)
            if (same_path(path, in_path))
                throw std::invalid_argument(flag + " " + path + " is also the input " + in_flag + " " + in_path +
                                            ": an output must not overwrite an input");
        for (size_t j = 0; j < i; ++j)
            if (same_path(path, outputs[j].second))
                throw std::invalid_argument(flag + " " + path + " and " + outputs[j].first + " " + outputs[j].second +
                                            " are the same path: give each output its own");
    }
}

}  // namespace exot
