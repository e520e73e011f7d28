#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <vector>

#include "engine/graph.h"

using namespace exot;

namespace {

// A node that writes `value` into every element of out (after reading in, if any).
void add_fill(Graph& g, const char* name, std::vector<ValueId> in, ValueId out, float value) {
    Graph* gp = &g;
    g.add_node(name, "fill", in, {out}, 0, [=] {
        float sum = 0.f;
        for (ValueId i : in) sum += gp->data(i)[0];
        float* o = gp->data(out);
        for (int64_t k = 0; k < gp->shape(out).numel(); ++k) o[k] = value + sum;
    });
}

}  // namespace

TEST_CASE("reuse_buffer: the output takes the input's buffer when this node is the input's last reader") {
    Graph g("reuse");
    const ValueId a = g.value("a", Shape{64});
    const ValueId b = g.value("b", Shape{64});
    const ValueId c = g.value("c", Shape{64});
    const ValueId d = g.value("d", Shape{64});
    add_fill(g, "make_a", {}, a, 1.f);
    add_fill(g, "a_to_b", {a}, b, 2.f);   // b may take a's buffer: a is dead after this node
    g.reuse_buffer(b, a);
    add_fill(g, "b_to_c", {b}, c, 3.f);   // and c b's (a chain over one buffer)
    g.reuse_buffer(c, b);
    add_fill(g, "c_to_d", {c}, d, 4.f);
    g.keep(d);
    g.plan();
    CHECK(g.data(b) == g.data(a));
    CHECK(g.data(c) == g.data(a));
    CHECK(g.data(d) != g.data(c));
    g.run();
    CHECK(g.data(d)[0] == doctest::Approx(4.f + 3.f + 2.f + 1.f));
}

TEST_CASE("reuse_buffer is ignored when the input is read later, kept, external or too small") {
    Graph g("no_reuse");
    std::vector<float> ext(64, 5.f);
    const ValueId a = g.value("a", Shape{64});
    const ValueId b = g.value("b", Shape{64});
    const ValueId c = g.value("c", Shape{64});
    const ValueId e = g.external("e", Shape{64}, ext.data());
    const ValueId f = g.value("f", Shape{64});
    const ValueId small = g.value("small", Shape{16});
    const ValueId big = g.value("big", Shape{32});
    add_fill(g, "make_a", {}, a, 1.f);
    add_fill(g, "a_to_b", {a}, b, 2.f);
    g.reuse_buffer(b, a);                 // a is read again below
    add_fill(g, "ab_to_c", {a, b}, c, 3.f);
    add_fill(g, "e_to_f", {e}, f, 1.f);
    g.reuse_buffer(f, e);                 // external memory is never reused
    add_fill(g, "make_small", {c}, small, 1.f);
    add_fill(g, "small_to_big", {small}, big, 1.f);
    g.reuse_buffer(big, small);           // does not fit
    g.keep(c);
    g.keep(f);
    g.keep(big);
    g.plan();
    CHECK(g.data(b) != g.data(a));
    CHECK(g.data(f) != ext.data());
    CHECK(g.data(big) != g.data(small));
    g.run();
    CHECK(g.data(c)[0] == doctest::Approx(3.f + 1.f + 3.f));
    CHECK(ext[0] == 5.f);
}
