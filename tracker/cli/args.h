// A small command-line parser for the exot subcommands: --key value / --flag options and
// positionals, with typed getters that reject bad values with a clear message.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace exot {

// Bad command-line usage: printed as "exot CMD: message", exit code 2.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class CliArgs {
public:
    // value_options take a value; flag_options do not. Anything else starting with "--" is an error.
    CliArgs(int argc, char** argv, const std::vector<std::string>& value_options,
            const std::vector<std::string>& flag_options);

    bool has(const std::string& opt) const { return values_.count(opt) != 0; }
    bool flag(const std::string& opt) const { return flags_.count(opt) != 0; }
    std::string str(const std::string& opt, const std::string& def = "") const;
    std::string required(const std::string& opt) const;
    int integer(const std::string& opt, int def, int min, int max) const;
    double number(const std::string& opt, double def) const;
    // All values given for a repeatable option (e.g. --data A --data B).
    std::vector<std::string> all(const std::string& opt) const;
    const std::vector<std::string>& positional() const { return positional_; }

private:
    std::map<std::string, std::vector<std::string>> values_;
    std::map<std::string, bool> flags_;
    std::vector<std::string> positional_;
};

// "1.5" -> 1.5; throws UsageError naming `what` for anything that is not a finite number.
double parse_number(const std::string& s, const std::string& what);
// "x,y,w,h" -> 4 finite numbers.
std::vector<double> parse_number_list(const std::string& s, const std::string& what);

}  // namespace exot
