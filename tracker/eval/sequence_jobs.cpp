#include "tracker/eval/sequence_jobs.h"

#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#include "tracker/eval/eval_files.h"
#include "tracker/io/text_file.h"

namespace exot {

std::vector<std::string> parse_sequence_selection(const std::string& spec) {
    std::vector<std::string> names;
    if (!spec.empty() && spec[0] == '@') {
        std::istringstream f;
        try {
            f.str(read_text_file(spec.substr(1), "the sequence list"));
        } catch (const std::runtime_error& e) {
            throw std::invalid_argument(std::string("--sequences: ") + e.what());
        }
        for (std::string l; std::getline(f, l);) {
            while (!l.empty() && (l.back() == '\r' || l.back() == ' ' || l.back() == '\t')) l.pop_back();
            if (!l.empty() && l[0] != '#') names.push_back(l);
        }
    } else {
        std::stringstream ss(spec);
        for (std::string n; std::getline(ss, n, ',');)
            if (!n.empty()) names.push_back(n);
    }
    if (names.empty()) throw std::invalid_argument("--sequences names no sequence");
    return names;
}

std::vector<SequenceJob> select_sequence_jobs(const std::vector<DatasetSplit>& splits, const std::string& out,
                                              const std::vector<std::string>& wanted_names, const std::string& root) {
    const std::set<std::string> wanted(wanted_names.begin(), wanted_names.end());
    std::set<std::string> found;
    std::vector<SequenceJob> jobs;
    for (const DatasetSplit& s : splits) {
        SequenceJob j;
        j.split = &s;
        j.out = s.name.empty() ? out : out + "/" + s.name;
        for (const Sequence& q : s.sequences)
            if (wanted.empty() || wanted.count(q.name)) {
                j.sequences.push_back(&q);
                found.insert(q.name);
            }
        jobs.push_back(j);
    }
    for (const std::string& n : wanted)
        if (!found.count(n)) throw std::invalid_argument("--sequences: no sequence named '" + n + "' under " + root);
    return jobs;
}

size_t drop_completed_sequences(std::vector<SequenceJob>& jobs, const RunFingerprint& wanted,
                                std::vector<std::string>& stale) {
    size_t dropped = 0;
    for (SequenceJob& j : jobs) {
        std::vector<const Sequence*> left;
        for (const Sequence* s : j.sequences) {
            bool complete = false;
            try {
                if (std::filesystem::exists(run_scores_path(j.out, s->name))) {
                    const SequenceRun r = read_sequence_run(j.out, s->name, s->size());
                    const std::string diff = fingerprint_differences(r.fingerprint, wanted);
                    complete = diff.empty();
                    if (!complete)
                        stale.push_back((j.split->name.empty() ? "" : j.split->name + "/") + s->name + ": " + diff);
                }
            } catch (const std::exception&) {
                complete = false;  // unreadable or partial: run it again
            }
            if (complete)
                ++dropped;
            else
                left.push_back(s);
        }
        j.sequences = left;
    }
    return dropped;
}

std::vector<const Sequence*> job_sequences(const std::vector<SequenceJob>& jobs) {
    std::vector<const Sequence*> all;
    for (const SequenceJob& j : jobs) all.insert(all.end(), j.sequences.begin(), j.sequences.end());
    return all;
}

size_t total_frames(const std::vector<const Sequence*>& seqs) {
    size_t n = 0;
    for (const Sequence* s : seqs) n += s->size();
    return n;
}

}  // namespace exot
