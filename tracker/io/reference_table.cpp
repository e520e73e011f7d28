#include "tracker/io/reference_table.h"

#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "tracker/io/text_file.h"

namespace exot {

bool ReferenceTable::has(const std::string& column) const {
    for (const std::string& c : columns)
        if (c == column) return true;
    return false;
}

double ReferenceTable::at(size_t i, const std::string& column) const {
    for (size_t c = 0; c < columns.size(); ++c)
        if (columns[c] == column) return rows.at(i).at(c);
    throw std::runtime_error("reference table has no column '" + column + "'");
}

ReferenceTable read_reference_table(const std::string& path) {
    std::istringstream f(read_text_file(path, "the reference table"));
    ReferenceTable t;
    std::string line;
    if (!std::getline(f, line)) throw std::runtime_error(path + ": empty");
    {
        std::stringstream ss(line);
        std::string c;
        while (std::getline(ss, c, '\t')) t.columns.push_back(c);
    }
    int lineno = 1;
    while (std::getline(f, line)) {
        ++lineno;
        if (line.empty()) continue;
        std::stringstream ss(line);
        std::string cell;
        std::vector<double> row;
        while (std::getline(ss, cell, '\t')) {
            char* end = nullptr;
            const double v = std::strtod(cell.c_str(), &end);
            if (cell.empty() || *end != '\0')
                throw std::runtime_error(path + ": line " + std::to_string(lineno) + ": '" + cell + "' is not a number");
            row.push_back(v);
        }
        if (row.size() != t.columns.size())
            throw std::runtime_error(path + ": line " + std::to_string(lineno) + " has " + std::to_string(row.size()) +
                                     " columns, the header " + std::to_string(t.columns.size()));
        t.rows.push_back(std::move(row));
    }
    return t;
}

}  // namespace exot
