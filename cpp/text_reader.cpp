#include "text_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#if defined(__unix__) || defined(__APPLE__)
#include <cerrno>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#define PYSKIN_POSIX_FILES 1
#else
#include <filesystem>
#include <fstream>
#include <sstream>
#endif

namespace pyskin {

namespace {

std::string too_large(unsigned long long size) {
    return "file is larger than 2 GiB (" + std::to_string(size) + " bytes)";
}

#ifdef PYSKIN_POSIX_FILES
// The path is stat'ed before open(), which would block on a FIFO, and the descriptor fstat'ed
// after it (O_NONBLOCK: opening a FIFO does not wait), so only a regular file of at most
// kMaxFileBytes is read, even if the path is swapped in between.
void check_regular(const std::string& path, const struct stat& st) {
    if (!S_ISREG(st.st_mode)) throw ParseError(path, 0, "is not a regular file");
    if (static_cast<unsigned long long>(st.st_size) > kMaxFileBytes) {
        throw ParseError(path, 0, too_large(static_cast<unsigned long long>(st.st_size)));
    }
}

std::string read_regular_file(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw ParseError(path, 0, "cannot open the file for reading");
    check_regular(path, st);
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw ParseError(path, 0, "cannot open the file for reading");
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    if (::fstat(fd, &st) != 0) throw ParseError(path, 0, "error while reading the file");
    check_regular(path, st);
    std::string text(static_cast<std::size_t>(st.st_size), '\0');
    std::size_t done = 0;
    for (;;) {
        if (done == text.size()) {  // read to the end: a file that grew is read up to the limit
            if (done > kMaxFileBytes) throw ParseError(path, 0, too_large(done));
            text.resize(std::min<std::size_t>(done + (std::size_t{1} << 16), kMaxFileBytes + 1));
        }
        const ssize_t n = ::read(fd, &text[done], text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw ParseError(path, 0, "error while reading the file");
        }
        if (n == 0) break;
        done += static_cast<std::size_t>(n);
    }
    text.resize(done);
    return text;
}
#else
// Portable: the same checks through std::filesystem before the stream opens the path.
std::string read_regular_file(const std::string& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec) throw ParseError(path, 0, "cannot open the file for reading");
    if (!std::filesystem::is_regular_file(status)) throw ParseError(path, 0, "is not a regular file");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) throw ParseError(path, 0, "cannot open the file for reading");
    if (size > kMaxFileBytes) throw ParseError(path, 0, too_large(size));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ParseError(path, 0, "cannot open the file for reading");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw ParseError(path, 0, "error while reading the file");
    std::string text = std::move(ss).str();
    if (text.size() > kMaxFileBytes) throw ParseError(path, 0, too_large(text.size()));
    return text;
}
#endif

}  // namespace

TextReader::TextReader(std::string path) : path_(std::move(path)), text_(read_regular_file(path_)) {
    if (text_.size() >= 3 && text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // UTF-8 BOM
}

static inline bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

bool TextReader::next_line() {
    while (pos_ < text_.size()) {
        std::size_t end = text_.find('\n', pos_);
        if (end == std::string::npos) end = text_.size();
        std::string_view line(text_.data() + pos_, end - pos_);
        pos_ = end + 1;
        ++line_no_;
        std::size_t hash = line.find('#');
        if (hash != std::string_view::npos) line = line.substr(0, hash);
        tokens_.clear();
        std::size_t i = 0;
        while (i < line.size()) {
            while (i < line.size() && is_space(line[i])) ++i;
            std::size_t start = i;
            while (i < line.size() && !is_space(line[i])) ++i;
            if (i > start) tokens_.push_back(line.substr(start, i - start));
        }
        if (!tokens_.empty()) return true;
    }
    tokens_.clear();
    return false;
}

std::string TextReader::quote(std::string_view token) {
    std::string out = "'";
    std::size_t n = 0;
    for (unsigned char c : token) {
        if (++n > 24) { out += "..."; break; }
        if (c >= 0x20 && c < 0x7f) {
            out += static_cast<char>(c);
        } else {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out += buf;
        }
    }
    return out + "'";
}

// Drops one leading '+' (from_chars does not take it), but not from "+-1" or "++1".
static std::string_view strip_plus(std::string_view t) {
    if (t.size() >= 2 && t.front() == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);
    return t;
}

float TextReader::to_float(std::string_view token, const char* what) const {
    const std::string_view t = strip_plus(token);
    float value = 0.0f;
    const char* first = t.data();
    const char* last = t.data() + t.size();
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range && ptr == last) {
        // from_chars reports underflow and overflow alike: strtod tells them apart.
        std::string copy(t);
        double d = std::strtod(copy.c_str(), nullptr);
        if (std::fabs(d) < 1.0) return static_cast<float>(d);  // underflow: rounds to (almost) zero
        fail(std::string(what) + " " + quote(token) + " is out of range for a 32-bit float");
    }
    if (ec != std::errc() || ptr != last) {
        fail("expected a number for " + std::string(what) + ", got " + quote(token));
    }
    if (!std::isfinite(value)) fail(std::string(what) + " must be finite, got " + quote(token));
    return value;
}

long long TextReader::to_int(std::string_view token, const char* what) const {
    const std::string_view t = strip_plus(token);
    long long value = 0;
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec == std::errc::result_out_of_range) fail(std::string(what) + " " + quote(token) + " is out of range");
    if (ec != std::errc() || ptr != t.data() + t.size() || t.empty()) {
        fail("expected an integer for " + std::string(what) + ", got " + quote(token));
    }
    return value;
}

}  // namespace pyskin
