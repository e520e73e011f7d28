#include "tracker/eval/eval_files.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "tracker/io/atomic_file.h"
#include "tracker/io/text_file.h"
#include "weights_format/key_value_text.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

void make_parent(const std::string& path) {
    const fs::path parent = fs::path(path).parent_path();
    if (parent.empty()) return;
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw std::runtime_error(parent.string() + ": cannot create folder (" + ec.message() + ")");
}

// Complete or absent (tracker/io/atomic_file.h): a killed job leaves no cut file behind.
void write_atomically(const std::string& path, const std::string& text) {
    make_parent(path);
    write_file_atomically(path, text);
}

std::string num(double v, const char* f) {
    if (std::isnan(v)) return "nan";
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v + 0.0);
    return buf;
}

std::vector<std::string> read_lines(const std::string& path) {
    std::istringstream f(read_text_file(path, "the result file"));
    std::vector<std::string> lines;
    for (std::string l; std::getline(f, l);) {
        if (!l.empty() && l.back() == '\r') l.pop_back();
        lines.push_back(l);
    }
    while (!lines.empty() && lines.back().empty()) lines.pop_back();
    return lines;
}

// Comma-separated numbers ("nan" parses).
std::vector<double> parse_fields(const std::string& line, size_t count, const std::string& path, size_t line_no) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
        char* end = nullptr;
        const double x = std::strtod(tok.c_str(), &end);
        while (end && (*end == ' ' || *end == '\t')) ++end;
        if (tok.empty() || end == tok.c_str() || *end != '\0') {
            v.clear();
            break;
        }
        v.push_back(x);
    }
    if (v.size() != count)
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected " + std::to_string(count) +
                                 " comma-separated numbers, got '" + line + "'");
    return v;
}

void check_count(size_t got, size_t frames, const std::string& path) {
    if (got != frames)
        throw std::runtime_error(path + ": " + std::to_string(got) + " lines for " + std::to_string(frames) +
                                 " frames");
}

}  // namespace

void SequenceRun::add(const Box& b, float c, float s, float sp, float sa, int e, double sec) {
    boxes.push_back(b);
    conf.push_back(c);
    score.push_back(s);
    score_perturbed.push_back(sp);
    score_avg.push_back(sa);
    exit.push_back(e);
    seconds.push_back(sec);
}

std::string run_boxes_path(const std::string& out_dir, const std::string& name) {
    return out_dir + "/" + name + ".txt";
}
std::string run_scores_path(const std::string& out_dir, const std::string& name) {
    return out_dir + "/" + name + "_scores.txt";
}
std::string run_times_path(const std::string& out_dir, const std::string& name) {
    return out_dir + "/times/" + name + "_time.txt";
}

void write_sequence_run(const std::string& out_dir, const std::string& name, const SequenceRun& r) {
    const size_t n = r.size();
    if (r.conf.size() != n || r.score.size() != n || r.score_perturbed.size() != n || r.score_avg.size() != n ||
        r.exit.size() != n || r.seconds.size() != n)
        throw std::invalid_argument("write_sequence_run: series of different lengths for " + name);
    std::string boxes, scores, times;
    for (size_t i = 0; i < n; ++i) {
        const Box& b = r.boxes[i];
        boxes += num(b.x, "%.4f") + "," + num(b.y, "%.4f") + "," + num(b.w, "%.4f") + "," + num(b.h, "%.4f") + "\n";
        times += num(r.seconds[i], "%.8f") + "\n";
    }
    scores = "# exot eval: " + fingerprint_words(r.fingerprint) + " init_frame=" + std::to_string(r.init_frame) +
             "\n# conf,score,score_perturbed,score_avg,exit\n";
    // %.9g: a float reads back to the same float, so a summary from the files equals one from memory.
    for (size_t i = 0; i < n; ++i)
        scores += num(r.conf[i], "%.9g") + "," + num(r.score[i], "%.9g") + "," + num(r.score_perturbed[i], "%.9g") +
                  "," + num(r.score_avg[i], "%.9g") + "," + std::to_string(r.exit[i]) + "\n";
    write_atomically(run_boxes_path(out_dir, name), boxes);
    write_atomically(run_times_path(out_dir, name), times);
    write_atomically(run_scores_path(out_dir, name), scores);
}

SequenceRun read_sequence_run(const std::string& out_dir, const std::string& name, size_t frames) {
    SequenceRun r;
    const std::string bp = run_boxes_path(out_dir, name), sp = run_scores_path(out_dir, name),
                      tp = run_times_path(out_dir, name);
    const std::vector<std::string> bl = read_lines(bp);
    check_count(bl.size(), frames, bp);
    const std::vector<std::string> tl = read_lines(tp);
    check_count(tl.size(), frames, tp);
    std::vector<std::string> sl;
    size_t line_no = 0;
    std::vector<size_t> sl_no;
    for (const std::string& l : read_lines(sp)) {
        ++line_no;
        if (!l.empty() && l[0] == '#') {
            // key=value settings on the first header line
            if (sl.empty() && line_no == 1) {
                const auto words = split_key_value_words(l.substr(1));
                r.fingerprint = parse_fingerprint(words);
                for (const auto& [key, value] : words)
                    if (key == "init_frame") r.init_frame = static_cast<size_t>(std::strtod(value.c_str(), nullptr));
            }
            continue;
        }
        sl.push_back(l);
        sl_no.push_back(line_no);
    }
    check_count(sl.size(), frames, sp);
    for (size_t i = 0; i < frames; ++i) {
        const std::vector<double> b = parse_fields(bl[i], 4, bp, i + 1);
        const std::vector<double> s = parse_fields(sl[i], 5, sp, sl_no[i]);
        const std::vector<double> t = parse_fields(tl[i], 1, tp, i + 1);
        if (!(s[4] == 0 || s[4] == 1 || s[4] == -1))
            throw std::runtime_error(sp + ":" + std::to_string(sl_no[i]) + ": exit must be 1, 0 or -1");
        r.add(Box{b[0], b[1], b[2], b[3]}, static_cast<float>(s[0]), static_cast<float>(s[1]), static_cast<float>(s[2]),
              static_cast<float>(s[3]), static_cast<int>(s[4]), t[0]);
    }
    return r;
}

}  // namespace exot
