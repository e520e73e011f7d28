// Reader of a reference per-frame table (the fixtures' frames.tsv): a header row of column
// names, then one row per frame. Used by `exot track --replay` and the parity tests.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace exot {

struct ReferenceTable {
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;
    // Value of `column` in row i; throws if the column is absent.
    double at(size_t i, const std::string& column) const;
    bool has(const std::string& column) const;
};

// Throws std::runtime_error("<path>: ...") for a missing file, a ragged row or a non-number.
ReferenceTable read_reference_table(const std::string& path);

}  // namespace exot
