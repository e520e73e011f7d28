// Graph runtime: a model is built once as an ordered list of nodes over named values, its
// buffers are planned once (values whose lifetimes do not overlap share memory), and it is
// then run any number of times without allocating. Each node is timed for bench/.
//
// A node is a closure over value ids; it asks the graph for its buffers with data(id) when it
// runs, so nodes stay plain functions of contiguous memory (no virtual dispatch in kernels).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "engine/tensor.h"

namespace exot {

using ValueId = int;

struct NodeStats {
    std::string name;
    std::string kind;     // "conv", "gemm", "attention", ... for per-kind tables
    double macs = 0;      // multiply-accumulates per run, counted from the shapes
    double total_ms = 0;  // accumulated over runs since reset_stats()
    int64_t runs = 0;
    // The products the node's algorithm actually computes, where that differs from `macs`
    // (a Winograd convolution computes fewer); negative: the same as macs.
    double executed_macs = -1;
};

class Graph {
public:
    explicit Graph(std::string name = "graph") : name_(std::move(name)) {}
    Graph(const Graph&) = delete;
    Graph& operator=(const Graph&) = delete;

    // A buffer planned inside the graph's arena. float_count may exceed shape.numel() (scratch).
    ValueId value(const std::string& name, Shape shape, size_t float_count = 0);
    // A buffer owned by the caller (graph inputs and persistent outputs); never planned.
    ValueId external(const std::string& name, Shape shape, float* data);
    // Keep a planned value alive until the end of the run (graph outputs, debug dumps).
    void keep(ValueId v);

    // fn runs the node; inputs/outputs determine lifetimes. A scratch buffer a node needs
    // only while it runs is listed among its outputs and read by nobody else.
    void add_node(const std::string& name, const std::string& kind, std::vector<ValueId> inputs,
                  std::vector<ValueId> outputs, double macs, std::function<void()> fn);

    // out may take over in's buffer (an op writing its result over an input it reads in the
    // same pass, e.g. a residual). Honoured at plan() when the node producing out is in's last
    // reader and in is neither external nor kept; otherwise out gets its own buffer. The op
    // must be correct either way.
    void reuse_buffer(ValueId out, ValueId in);
    // The last node added computes `macs` products instead of its counted ones (NodeStats).
    void set_executed_macs(double macs);

    // Assigns arena offsets (greedy by size over lifetime intervals) and allocates once.
    void plan();
    bool planned() const { return planned_; }
    void run();

    float* data(ValueId v);
    const Shape& shape(ValueId v) const;
    ValueId find(const std::string& name) const;   // -1 if absent
    Tensor tensor(ValueId v) { return Tensor::view(data(v), shape(v)); }

    const std::string& name() const { return name_; }
    const std::vector<NodeStats>& stats() const { return stats_; }
    void reset_stats();
    double total_macs() const;
    double total_executed_macs() const;   // executed_macs where set, else macs
    size_t arena_bytes() const { return arena_bytes_; }
    // What the planned values would take without sharing (to report the plan's saving).
    size_t unplanned_bytes() const;
    size_t node_count() const { return nodes_.size(); }

private:
    struct Value {
        std::string name;
        Shape shape;
        size_t floats = 0;
        float* ext = nullptr;
        bool kept = false;
        int first = -1, last = -1;   // node indices defining / last using it
        size_t offset = 0;           // in floats, into the arena
        ValueId shares = -1;         // set by plan(): lives in this value's buffer (reuse_buffer)
    };
    struct Node {
        std::vector<ValueId> inputs, outputs;
        std::function<void()> fn;
    };

    std::string name_;
    std::vector<Value> values_;
    std::vector<Node> nodes_;
    std::vector<NodeStats> stats_;
    std::vector<std::pair<ValueId, ValueId>> reuse_;   // (out, in) hints
    AlignedPtr arena_;
    size_t arena_bytes_ = 0;
    bool planned_ = false;
};

}  // namespace exot
