// ParseError: what every parser throws. Names the file, the 1-based line (0 = no single line)
// and a reason a person understands.
#pragma once
#include <stdexcept>
#include <string>

namespace pyskin {

class ParseError : public std::runtime_error {
public:
    ParseError(std::string path, std::size_t line, std::string reason)
        : std::runtime_error(format(path, line, reason)),
          path_(std::move(path)), line_(line), reason_(std::move(reason)) {}

    const std::string& path() const { return path_; }
    std::size_t line() const { return line_; }  // 0 when no single line is at fault
    const std::string& reason() const { return reason_; }

private:
    static std::string format(const std::string& path, std::size_t line, const std::string& reason) {
        return line ? path + ":" + std::to_string(line) + ": " + reason : path + ": " + reason;
    }
    std::string path_;
    std::size_t line_;
    std::string reason_;
};

}  // namespace pyskin
