#include "weights_format/key_value_text.h"

#include <sstream>

namespace exot {

std::string trim_blanks(const std::string& s) {
    const char* blanks = " \t\r";
    const size_t b = s.find_first_not_of(blanks);
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(blanks) - b + 1);
}

std::vector<KeyValueLine> split_key_value_lines(const std::string& text, KeyValueComments comments) {
    std::vector<KeyValueLine> lines;
    std::stringstream ss(text);
    std::string raw;
    for (int line_no = 1; std::getline(ss, raw); ++line_no) {
        KeyValueLine l;
        l.line_no = line_no;
        l.text = trim_blanks(comments == KeyValueComments::Trailing ? raw.substr(0, raw.find('#')) : raw);
        if (l.text.empty() || l.text[0] == '#') continue;
        const size_t eq = l.text.find('=');
        l.has_equals = eq != std::string::npos;
        if (l.has_equals) {
            l.key = trim_blanks(l.text.substr(0, eq));
            l.value = trim_blanks(l.text.substr(eq + 1));
        }
        lines.push_back(std::move(l));
    }
    return lines;
}

std::vector<std::pair<std::string, std::string>> split_key_value_words(const std::string& line) {
    std::vector<std::pair<std::string, std::string>> out;
    std::stringstream ss(line);
    for (std::string word; ss >> word;) {
        const size_t eq = word.find('=');
        if (eq != std::string::npos) out.emplace_back(word.substr(0, eq), word.substr(eq + 1));
    }
    return out;
}

}  // namespace exot
