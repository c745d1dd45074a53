// TextReader: reads a whole text file at once and walks it line by line, splitting each line
// into whitespace-separated tokens. Shared by the .skel, .obj and .attach parsers.
// Accepts CRLF, a UTF-8 BOM, tabs and '#' comments. Numbers are parsed with std::from_chars
// and must be finite. Only a regular file of at most kMaxFileBytes is read: a FIFO, device or
// directory is refused before it is opened (opening a FIFO blocks), a larger file before a
// byte is allocated (the Python readers share both rules, pyskin/_files.py).
#pragma once
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "parse_error.h"

namespace pyskin {

// The largest file a parser reads (pyskin._files.MAX_FILE_BYTES is the same number).
inline constexpr std::size_t kMaxFileBytes = std::size_t{1} << 31;

class TextReader {
public:
    // Reads the whole file; throws ParseError (line 0) when it cannot be read, is not a
    // regular file or is larger than kMaxFileBytes.
    explicit TextReader(std::string path);

    // Advances to the next line that has at least one token (after stripping comments).
    // Returns false at the end of the file.
    bool next_line();

    std::size_t line_number() const { return line_no_; }
    const std::vector<std::string_view>& tokens() const { return tokens_; }

    // Parsers of one token of the current line; they throw ParseError naming this line.
    float to_float(std::string_view token, const char* what) const;
    long long to_int(std::string_view token, const char* what) const;

    [[noreturn]] void fail(const std::string& reason) const { throw ParseError(path_, line_no_, reason); }
    [[noreturn]] void fail_file(const std::string& reason) const { throw ParseError(path_, 0, reason); }

    // A short printable rendering of a token for error messages (escapes binary, truncates).
    static std::string quote(std::string_view token);

private:
    std::string path_;
    std::string text_;
    std::size_t pos_ = 0;
    std::size_t line_no_ = 0;
    std::vector<std::string_view> tokens_;
};

}  // namespace pyskin
