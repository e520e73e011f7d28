// The pieces of JSON every writer of the project shares (`exot track --jsonl`, the eval
// summary, the bench figures): string literals with escapes and numbers with null for
// non-finite values. Layout (indentation, key order) stays with each writer.
#pragma once

#include <string>

namespace exot {

// `s` as a JSON string literal, quotes included: '"' and '\' escaped, control bytes as \u00XX.
std::string json_string(const std::string& s);

// The shortest decimal that reads back as exactly `v` (89.1, not 89.099999999999994), or null
// when not finite. The float overload gives the shortest that reads back as the float.
std::string json_shortest(double v);
std::string json_shortest(float v);
// The same without the null: "nan", "inf", "-inf" for non-finite values (for text tables).
std::string shortest_text(double v);
std::string shortest_text(float v);

// `v` as %.<digits>g, or null when it is not finite (JSON has no NaN or infinity). A negative
// zero stays "-0": writers that want "0" pass v + 0.0.
std::string json_number(double v, int digits);

}  // namespace exot
