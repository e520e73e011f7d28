#include "tracker/eval/exit_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace exot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_scores(const std::vector<double>& v, const char* what) {
    for (size_t i = 0; i < v.size(); ++i)
        if (std::isnan(v[i]))
            throw std::invalid_argument(std::string(what) + " score " + std::to_string(i) + " is NaN");
}

size_t count_at_or_above(const std::vector<double>& v, double t) {
    size_t n = 0;
    for (double s : v) n += s >= t;
    return n;
}

}  // namespace

void split_by_presence(const std::vector<double>& scores, const std::vector<bool>& present,
                       std::vector<double>& present_scores, std::vector<double>& absent_scores) {
    if (scores.size() != present.size())
        throw std::invalid_argument("split_by_presence: " + std::to_string(scores.size()) + " scores but " +
                                    std::to_string(present.size()) + " labels");
    present_scores.clear();
    absent_scores.clear();
    for (size_t i = 0; i < scores.size(); ++i) (present[i] ? present_scores : absent_scores).push_back(scores[i]);
}

double auroc(const std::vector<double>& present, const std::vector<double>& absent) {
    check_scores(present, "present");
    check_scores(absent, "absent");
    if (present.empty() || absent.empty()) return kNaN;
    std::vector<double> a = absent;
    std::sort(a.begin(), a.end());
    // Twice the Mann-Whitney U in integers (a win counts 2, a tie 1), so the sum is exact.
    uint64_t twice_u = 0;
    for (double p : present) {
        const auto lo = std::lower_bound(a.begin(), a.end(), p);
        const auto hi = std::upper_bound(lo, a.end(), p);
        twice_u += 2 * static_cast<uint64_t>(lo - a.begin()) + static_cast<uint64_t>(hi - lo);
    }
    return static_cast<double>(twice_u) / (2.0 * static_cast<double>(present.size()) * static_cast<double>(a.size()));
}

double present_threshold(const std::vector<double>& present, double tpr) {
    if (!(tpr > 0) || !(tpr <= 1)) throw std::invalid_argument("present_threshold: the TPR must be in (0, 1]");
    check_scores(present, "present");
    if (present.empty()) return kNaN;
    const size_t p = present.size();
    // k = ceil(tpr * P); the tiny slack keeps 0.95 * 20 (= 19.000000000000004 or so in binary)
    // from becoming 20.
    size_t k = static_cast<size_t>(std::ceil(tpr * static_cast<double>(p) - 1e-9));
    k = std::min(std::max<size_t>(k, 1), p);
    std::vector<double> v = present;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k - 1), v.end(), std::greater<double>());
    return v[k - 1];
}

Rates rates_at(const std::vector<double>& present, const std::vector<double>& absent, double phi) {
    check_scores(present, "present");
    check_scores(absent, "absent");
    Rates r;
    r.threshold = phi;
    r.tpr = present.empty() ? kNaN : static_cast<double>(count_at_or_above(present, phi)) / static_cast<double>(present.size());
    r.fpr = absent.empty() ? kNaN : static_cast<double>(count_at_or_above(absent, phi)) / static_cast<double>(absent.size());
    return r;
}

Rates fpr_at_tpr(const std::vector<double>& present, const std::vector<double>& absent, double tpr) {
    const double phi = present_threshold(present, tpr);
    if (std::isnan(phi)) return Rates{kNaN, kNaN, kNaN};
    return rates_at(present, absent, phi);
}

double numpy_sum(const double* a, size_t n) {
    if (n < 8) {
        double r = 0.;
        for (size_t i = 0; i < n; ++i) r += a[i];
        return r;
    }
    if (n <= 128) {
        double r[8];
        for (int j = 0; j < 8; ++j) r[j] = a[j];
        size_t i = 8;
        for (; i < n - n % 8; i += 8)
            for (int j = 0; j < 8; ++j) r[j] += a[i + static_cast<size_t>(j)];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) res += a[i];
        return res;
    }
    size_t n2 = n / 2;
    n2 -= n2 % 8;
    return numpy_sum(a, n2) + numpy_sum(a + n2, n - n2);
}

UpstreamOodMetrics upstream_fpr_auroc(const std::vector<double>& present, const std::vector<double>& absent,
                                      bool sort_first) {
    check_scores(present, "present");
    check_scores(absent, "absent");
    UpstreamOodMetrics m;
    if (present.empty() || absent.empty()) {
        m.tnr = m.auroc = m.neg_threshold = kNaN;
        return m;
    }
    // Upstream's "in" = target_visible == 0 frames, "out" = visible frames.
    std::vector<double> in = absent, out = present;
    if (sort_first) {
        std::sort(in.begin(), in.end());
        std::sort(out.begin(), out.end());
    }
    const long num_k = static_cast<long>(in.size()), num_n = static_cast<long>(out.size());
    const size_t len = in.size() + out.size() + 1;
    m.tp.assign(len, -1);
    m.fp.assign(len, -1);
    m.tp[0] = num_k;
    m.fp[0] = num_n;
    long k = 0, n = 0;
    for (size_t l = 0; l + 1 < len; ++l) {
        if (k == num_k) {  // the rest of the out scores count down
            for (size_t j = l + 1; j < len; ++j) {
                m.tp[j] = m.tp[l];
                m.fp[j] = m.fp[l] - static_cast<long>(j - l);
            }
            break;
        }
        if (n == num_n) {
            for (size_t j = l + 1; j < len; ++j) {
                m.tp[j] = m.tp[l] - static_cast<long>(j - l);
                m.fp[j] = m.fp[l];
            }
            break;
        }
        if (out[static_cast<size_t>(n)] < in[static_cast<size_t>(k)]) {
            ++n;
            m.tp[l + 1] = m.tp[l];
            m.fp[l + 1] = m.fp[l] - 1;
        } else {
            ++k;
            m.tp[l + 1] = m.tp[l] - 1;
            m.fp[l + 1] = m.fp[l];
        }
    }
    m.neg_threshold = out[static_cast<size_t>(n > 0 ? n - 1 : num_n - 1)];  // Python's out[-1] for n == 0

    // TNR at the first point whose tp / |in| is closest to 0.95 (np.argmin keeps the first).
    size_t best = 0;
    double best_gap = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < len; ++j) {
        const double gap = std::fabs(static_cast<double>(m.tp[j]) / static_cast<double>(num_k) - 0.95);
        if (gap < best_gap) {
            best_gap = gap;
            best = j;
        }
    }
    m.tnr = 1.0 - static_cast<double>(m.fp[best]) / static_cast<double>(num_n);

    // tpr, fpr with 1 prepended and 0 appended; area = -trapz(1 - fpr, tpr).
    std::vector<double> tpr(len + 2), fpr(len + 2);
    tpr[0] = fpr[0] = 1.0;
    tpr[len + 1] = fpr[len + 1] = 0.0;
    for (size_t j = 0; j < len; ++j) {
        tpr[j + 1] = static_cast<double>(m.tp[j]) / static_cast<double>(m.tp[0]);
        fpr[j + 1] = static_cast<double>(m.fp[j]) / static_cast<double>(m.fp[0]);
    }
    std::vector<double> terms(len + 1);
    for (size_t j = 0; j + 1 < len + 2; ++j) {
        const double d = tpr[j + 1] - tpr[j];
        terms[j] = d * ((1.0 - fpr[j + 1]) + (1.0 - fpr[j])) / 2.0;
    }
    m.auroc = -numpy_sum(terms.data(), terms.size());
    return m;
}

}  // namespace exot
