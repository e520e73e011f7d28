#include "tracker/io/text_file.h"

#include <fstream>
#include <stdexcept>

namespace exot {

void write_text_file(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::trunc);
    f << text;
    if (!f) throw std::runtime_error(path + ": cannot write");
}

}  // namespace exot
