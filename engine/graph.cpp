#include "engine/graph.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace exot {
namespace {

constexpr size_t kAlignFloats = kTensorAlign / sizeof(float);

size_t round_up(size_t n) { return (n + kAlignFloats - 1) / kAlignFloats * kAlignFloats; }

}  // namespace

ValueId Graph::value(const std::string& name, Shape shape, size_t float_count) {
    if (planned_) throw std::logic_error(name_ + ": value '" + name + "' added after planning");
    Value v;
    v.name = name;
    v.floats = std::max(float_count, static_cast<size_t>(shape.numel()));
    v.shape = std::move(shape);
    values_.push_back(std::move(v));
    return static_cast<ValueId>(values_.size() - 1);
}

ValueId Graph::external(const std::string& name, Shape shape, float* data) {
    if (!data) throw std::invalid_argument(name_ + ": external value '" + name + "' has no memory");
    Value v;
    v.name = name;
    v.floats = static_cast<size_t>(shape.numel());
    v.shape = std::move(shape);
    v.ext = data;
    values_.push_back(std::move(v));
    return static_cast<ValueId>(values_.size() - 1);
}

void Graph::keep(ValueId v) { values_.at(static_cast<size_t>(v)).kept = true; }

void Graph::add_node(const std::string& name, const std::string& kind, std::vector<ValueId> inputs,
                     std::vector<ValueId> outputs, double macs, std::function<void()> fn) {
    if (planned_) throw std::logic_error(name_ + ": node '" + name + "' added after planning");
    const int idx = static_cast<int>(nodes_.size());
    for (ValueId id : inputs) {
        Value& v = values_.at(static_cast<size_t>(id));
        if (!v.ext && v.first < 0)
            throw std::logic_error(name_ + ": node '" + name + "' reads '" + v.name + "' before any node writes it");
        v.last = std::max(v.last, idx);
    }
    for (ValueId id : outputs) {
        Value& v = values_.at(static_cast<size_t>(id));
        if (v.first < 0) v.first = idx;
        v.last = std::max(v.last, idx);
    }
    nodes_.push_back({std::move(inputs), std::move(outputs), std::move(fn)});
    stats_.push_back({name, kind, macs, 0.0, 0});
}

void Graph::reuse_buffer(ValueId out, ValueId in) {
    if (planned_) throw std::logic_error(name_ + ": reuse_buffer after planning");
    values_.at(static_cast<size_t>(out));
    values_.at(static_cast<size_t>(in));
    reuse_.emplace_back(out, in);
}

void Graph::plan() {
    if (planned_) return;
    const int end = static_cast<int>(nodes_.size());
    for (Value& v : values_)
        if (!v.ext && v.first >= 0 && v.kept) v.last = end;
    // Buffer reuse: out joins the buffer of in (or of the value in already shares), which then
    // lives until out's last use. Only where out is born at in's last reader, so nothing reads
    // in afterwards; an owner whose lifetime an earlier hint already extended is not reused.
    std::vector<int> own_last(values_.size());
    for (size_t i = 0; i < values_.size(); ++i) own_last[i] = values_[i].last;
    std::vector<bool> extended(values_.size(), false);
    for (const auto& [out, in] : reuse_) {
        Value& o = values_[static_cast<size_t>(out)];
        const Value& src = values_[static_cast<size_t>(in)];
        const ValueId owner = src.shares >= 0 ? src.shares : in;
        Value& w = values_[static_cast<size_t>(owner)];
        if (out == in || o.ext || o.first < 0 || o.shares >= 0 || src.ext || src.kept || w.ext || w.kept) continue;
        if (src.first < 0 || own_last[static_cast<size_t>(in)] != o.first || o.floats > w.floats) continue;
        if (extended[static_cast<size_t>(owner)] && src.shares < 0) continue;
        bool owns_others = false;   // out must not already hold other values
        for (const Value& v : values_) owns_others = owns_others || v.shares == out;
        if (owns_others) continue;
        o.shares = owner;
        w.last = std::max(w.last, o.last);
        extended[static_cast<size_t>(owner)] = true;
    }
    std::vector<size_t> order;
    for (size_t i = 0; i < values_.size(); ++i) {
        Value& v = values_[i];
        if (v.ext || v.first < 0 || v.shares >= 0) continue;
        order.push_back(i);
    }
    // Largest first; each value takes the lowest offset free during its whole lifetime.
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return values_[a].floats > values_[b].floats; });
    std::vector<size_t> placed;
    size_t total = 0;
    for (size_t i : order) {
        Value& v = values_[i];
        const size_t need = round_up(v.floats);
        std::vector<std::pair<size_t, size_t>> busy;  // [begin, end) in floats
        for (size_t j : placed) {
            const Value& o = values_[j];
            if (o.first <= v.last && v.first <= o.last) busy.emplace_back(o.offset, o.offset + round_up(o.floats));
        }
        std::sort(busy.begin(), busy.end());
        size_t off = 0;
        for (const auto& b : busy) {
            if (off + need <= b.first) break;
            off = std::max(off, b.second);
        }
        v.offset = off;
        total = std::max(total, off + need);
        placed.push_back(i);
    }
    for (Value& v : values_)
        if (v.shares >= 0) v.offset = values_[static_cast<size_t>(v.shares)].offset;
    arena_bytes_ = total * sizeof(float);
    arena_ = aligned_alloc_floats(std::max<size_t>(total, 1));
    std::fill(arena_.get(), arena_.get() + std::max<size_t>(total, 1), 0.0f);
    planned_ = true;
}

void Graph::run() {
    if (!planned_) plan();
    using clock = std::chrono::steady_clock;
    for (size_t i = 0; i < nodes_.size(); ++i) {
        const auto t0 = clock::now();
        nodes_[i].fn();
        stats_[i].total_ms += std::chrono::duration<double, std::milli>(clock::now() - t0).count();
        ++stats_[i].runs;
    }
}

float* Graph::data(ValueId id) {
    Value& v = values_.at(static_cast<size_t>(id));
    if (v.ext) return v.ext;
    if (!planned_) throw std::logic_error(name_ + ": data('" + v.name + "') before planning");
    return arena_.get() + v.offset;
}

const Shape& Graph::shape(ValueId v) const { return values_.at(static_cast<size_t>(v)).shape; }

ValueId Graph::find(const std::string& name) const {
    for (size_t i = 0; i < values_.size(); ++i)
        if (values_[i].name == name) return static_cast<ValueId>(i);
    return -1;
}

void Graph::reset_stats() {
    for (NodeStats& s : stats_) {
        s.total_ms = 0;
        s.runs = 0;
    }
}

void Graph::set_executed_macs(double macs) {
    if (!stats_.empty()) stats_.back().executed_macs = macs;
}

double Graph::total_executed_macs() const {
    double m = 0;
    for (const NodeStats& s : stats_) m += s.executed_macs >= 0 ? s.executed_macs : s.macs;
    return m;
}

double Graph::total_macs() const {
    double m = 0;
    for (const NodeStats& s : stats_) m += s.macs;
    return m;
}

size_t Graph::unplanned_bytes() const {
    size_t n = 0;
    for (const Value& v : values_)
        if (!v.ext && v.first >= 0) n += round_up(v.floats) * sizeof(float);
    return n;
}

}  // namespace exot
