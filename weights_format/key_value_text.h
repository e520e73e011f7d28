// "key = value" text, the one syntax of the weights file's config section, the tracker
// options file (tracker/io/options_file.h) and the settings line of eval's score files:
// the splitting lives here, each reader keeps its own keys, values and messages.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace exot {

// Where a comment starts: only a line whose first non-blank character is '#' (the weights
// config, whose values may hold '#'), or anywhere on a line (the options file).
enum class KeyValueComments { WholeLine, Trailing };

struct KeyValueLine {
    int line_no = 0;       // 1-based, in the text
    std::string text;      // the line without comment and surrounding blanks
    bool has_equals = false;
    std::string key, value;  // around the first '=', blanks trimmed (empty without '=')
};

// The lines of `text` that hold something (blank and comment lines skipped), in order. A line
// without '=' is kept with has_equals false, for the caller to reject in its own words.
std::vector<KeyValueLine> split_key_value_lines(const std::string& text, KeyValueComments comments);

// The blank-separated words of `line` that hold '=' ("a=1 b=2 note" -> {a,1},{b,2}); the
// others are skipped.
std::vector<std::pair<std::string, std::string>> split_key_value_words(const std::string& line);

// `s` without leading and trailing spaces, tabs and carriage returns.
std::string trim_blanks(const std::string& s);

}  // namespace exot
