#include "tracker/eval/eval_shards.h"

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <stdexcept>
#include <tuple>

namespace exot {
namespace {

bool parse_count(const std::string& s, size_t& v) {
    if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos) return false;
    v = static_cast<size_t>(std::strtoul(s.c_str(), nullptr, 10));
    return true;
}

}  // namespace

ShardSpec parse_shard(const std::string& spec) {
    const size_t slash = spec.find('/');
    ShardSpec s;
    if (slash == std::string::npos || !parse_count(spec.substr(0, slash), s.index) ||
        !parse_count(spec.substr(slash + 1), s.count) || s.count < 1 || s.count > 100000)
        throw std::invalid_argument("--shard must be K/N with whole numbers, 1 <= N <= 100000, got '" + spec + "'");
    if (s.index >= s.count)
        throw std::invalid_argument("--shard " + spec + ": K counts from 0 and must be below N (0.." +
                                    std::to_string(s.count - 1) +
                                    "), as SLURM_ARRAY_TASK_ID does for --array=0-" + std::to_string(s.count - 1));
    return s;
}

std::vector<size_t> shard_assignment(const std::vector<SequenceJob>& jobs, size_t count) {
    struct Item {
        size_t frames;
        std::string split, name;
        size_t at;
    };
    std::vector<Item> items;
    for (const SequenceJob& j : jobs)
        for (const Sequence* s : j.sequences) items.push_back(Item{s->size(), j.split->name, s->name, items.size()});
    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
        return std::tie(b.frames, a.split, a.name) < std::tie(a.frames, b.split, b.name);
    });
    std::vector<size_t> load(count, 0), part(items.size(), 0);
    for (const Item& it : items) {
        const size_t k = static_cast<size_t>(std::min_element(load.begin(), load.end()) - load.begin());
        part[it.at] = k;
        load[k] += it.frames;
    }
    return part;
}

void keep_shard(std::vector<SequenceJob>& jobs, ShardSpec s) {
    const std::vector<size_t> part = shard_assignment(jobs, s.count);
    size_t i = 0;
    for (SequenceJob& j : jobs) {
        std::vector<const Sequence*> kept;
        for (const Sequence* q : j.sequences)
            if (part[i++] == s.index) kept.push_back(q);
        j.sequences = kept;
    }
}

}  // namespace exot
