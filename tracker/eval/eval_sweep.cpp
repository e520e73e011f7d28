#include "tracker/eval/eval_sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>

namespace exot {
namespace {

const char* kKeys[] = {"epsilon", "exit_threshold", "exit_window", "exit_hold"};

std::string canonical_key(std::string k) {
    std::replace(k.begin(), k.end(), '-', '_');
    for (const char* known : kKeys)
        if (k == known) return k;
    throw std::invalid_argument("--sweep: unknown setting '" + k +
                                "' (epsilon, exit_threshold, exit_window or exit_hold)");
}

double parse_value(const std::string& key, const std::string& text) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || *end != '\0' || !std::isfinite(v))
        throw std::invalid_argument("--sweep " + key + ": '" + text + "' is not a number");
    if (key == "epsilon" && v < 0) throw std::invalid_argument("--sweep epsilon: values must be >= 0");
    if (key == "exit_window" && (v < 1 || v != std::floor(v) || v > (1 << 20)))
        throw std::invalid_argument("--sweep exit_window: values must be whole numbers >= 1");
    if (key == "exit_hold" && v != 0 && v != 1) throw std::invalid_argument("--sweep exit_hold: values must be 0 or 1");
    return v;
}

std::string pct(double v) {
    char buf[32];
    if (std::isnan(v))
        std::snprintf(buf, sizeof buf, "%8s", "n/a");
    else
        std::snprintf(buf, sizeof buf, "%8.1f", 100.0 * v + 0.0);
    return buf;
}

}  // namespace

std::vector<SweepSetting> parse_sweep(const std::vector<std::string>& specs) {
    std::vector<SweepSetting> out = {SweepSetting{}};
    std::set<std::string> seen;
    for (const std::string& spec : specs) {
        const size_t eq = spec.find('=');
        if (eq == std::string::npos) throw std::invalid_argument("--sweep needs KEY=V1,V2,..., got '" + spec + "'");
        const std::string key = canonical_key(spec.substr(0, eq));
        if (!seen.insert(key).second) throw std::invalid_argument("--sweep: " + key + " given twice");
        std::vector<std::string> texts;
        std::stringstream ss(spec.substr(eq + 1));
        for (std::string t; std::getline(ss, t, ',');) texts.push_back(t);
        if (texts.empty()) throw std::invalid_argument("--sweep " + key + ": no values");
        std::vector<SweepSetting> next;
        for (const SweepSetting& s : out)
            for (const std::string& t : texts) {
                SweepSetting n = s;
                n.values.emplace_back(key, parse_value(key, t));
                n.label += (n.label.empty() ? "" : ",") + key + "=" + t;
                next.push_back(n);
            }
        out = next;
    }
    std::set<std::string> labels;
    for (const SweepSetting& s : out)
        if (!labels.insert(s.label).second) throw std::invalid_argument("--sweep: " + s.label + " given twice");
    return out;
}

TrackerOptions apply_sweep_setting(TrackerOptions o, const SweepSetting& s) {
    for (const auto& [key, v] : s.values) {
        if (key == "epsilon")
            o.epsilon = v;
        else if (key == "exit_threshold")
            o.exit_threshold = v;
        else if (key == "exit_window")
            o.exit_window = static_cast<int>(v);
        else if (key == "exit_hold")
            o.exit_hold = static_cast<int>(v);
    }
    return o;
}

std::string format_sweep_table(const std::vector<SweepSetting>& settings, const std::vector<EvalSummary>& results,
                               bool upstream) {
    size_t w = 7;
    for (const SweepSetting& s : settings) w = std::max(w, s.label.size());
    std::string o = "sweep over " + std::to_string(settings.size()) + " settings" +
                    (upstream ? " (upstream-compatible computations)" : "") + ", percent:\n";
    char buf[512];
    std::snprintf(buf, sizeof buf, "%-*s %8s %8s %8s %8s %8s %8s %8s %8s %8s\n", int(w), "setting", "AUC", "OP75",
                  "P_norm", "FPR95", "AUROC", "TPRphi", "FPRphi", "S-FPR95", "S-AUROC");
    o += buf;
    for (size_t i = 0; i < settings.size() && i < results.size(); ++i) {
        const EvalSummary& r = results[i];
        o += settings[i].label + std::string(w - settings[i].label.size(), ' ') + " " + pct(r.box.auc) + " " +
             pct(r.box.op75) + " " + pct(r.box.norm_precision20) + " " + pct(r.exot.fpr95) + " " +
             pct(r.exot.auroc) + " " + pct(r.exot.tpr) + " " + pct(r.exot.fpr) + " " + pct(r.stark.fpr95) + " " +
             pct(r.stark.auroc) + "\n";
    }
    o += "(FPR95, AUROC, TPRphi, FPRphi: EXOT's ODIN score and exit decision; S-: the STARK baseline, conf > 0.5)\n";
    return o;
}

}  // namespace exot
