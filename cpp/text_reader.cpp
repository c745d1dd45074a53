#include "text_reader.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace pyskin {

TextReader::TextReader(std::string path) : path_(std::move(path)) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) throw ParseError(path_, 0, "cannot open the file for reading");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw ParseError(path_, 0, "error while reading the file");
    text_ = std::move(ss).str();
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
