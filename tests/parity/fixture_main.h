// main() for tests that need the shared fixtures: without them the whole executable is
// reported as skipped (exit 77, CTest's SKIP_RETURN_CODE) unless they are required.
#pragma once
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>

#include "tests/support/test_support.h"

int main(int argc, char** argv) {
    if (exot_test::fixtures_dir().empty() || !exot_test::file_exists(exot_test::seed1_weights())) {
        if (exot_test::fixtures_required()) {
            std::fprintf(stderr, "FAIL: fixtures or %s missing and EXOT_REQUIRE_FIXTURES=1\n",
                         exot_test::seed1_weights().c_str());
            return 1;
        }
        std::printf("skipped: shared fixtures not found (set EXOT_FIXTURES or place them at ../shared/fixtures)\n");
        return 77;
    }
    doctest::Context ctx(argc, argv);
    return ctx.run();
}
