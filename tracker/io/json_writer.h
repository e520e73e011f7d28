// The pieces of JSON every writer of the project shares (`exot track --jsonl`, the eval
// summary, the bench figures): string literals with escapes and numbers with null for
// non-finite values. Layout (indentation, key order) stays with each writer.
#pragma once

#include <string>

namespace exot {

// `s` as a JSON string literal, quotes included: '"' and '\' escaped, control bytes as \u00XX.
std::string json_string(const std::string& s);

// `v` as %.<digits>g, or null when it is not finite (JSON has no NaN or infinity). A negative
// zero stays "-0": writers that want "0" pass v + 0.0.
std::string json_number(double v, int digits);

}  // namespace exot
