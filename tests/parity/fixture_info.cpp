// `exot info` on the converted seed-1 checkpoint reports the manifest's parameter count.
#include "tests/parity/fixture_main.h"

#include <fstream>
#include <sstream>

#include "tests/support/cli_runner.h"

namespace {

// Sum of all values and of learnable parameters, counted from the manifest itself.
void manifest_counts(long long* values, long long* learnable) {
    std::ifstream f(exot_test::fixtures_dir() + "/exot_st50_params.tsv");
    std::string line;
    std::getline(f, line);  // header
    *values = *learnable = 0;
    while (std::getline(f, line)) {
        std::stringstream ss(line);
        std::string name, shape, dtype;
        std::getline(ss, name, '\t');
        std::getline(ss, shape, '\t');
        std::getline(ss, dtype, '\t');
        long long n = 1;
        if (shape != "scalar") {
            std::stringstream sh(shape);
            std::string d;
            while (std::getline(sh, d, ',')) n *= std::stoll(d);
        }
        *values += n;
        const bool stat = name.find("running_") != std::string::npos || dtype == "int64";
        const bool frozen = name.rfind("backbone.", 0) == 0 &&
                            (name.find(".bn") != std::string::npos || name.find("downsample.1") != std::string::npos);
        if (!stat && !frozen) *learnable += n;
    }
}

}  // namespace

TEST_CASE("exot info reports the manifest's parameter count") {
    long long values = 0, learnable = 0;
    manifest_counts(&values, &learnable);
    CHECK(values == 32044552);
    CHECK(learnable == 31979387);
    std::string out;
    const int rc = exot_test::run(exot_test::exot_bin() + " info " + exot_test::seed1_weights(), &out);
    INFO(out);
    CHECK(rc == 0);
    CHECK(out.find("tensors          491") != std::string::npos);
    CHECK(out.find(std::to_string(learnable) + " learnable (" + std::to_string(values) + " values") != std::string::npos);
    CHECK(out.find("verified         yes") != std::string::npos);
}
