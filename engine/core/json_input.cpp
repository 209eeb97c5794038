#include "engine/core/json_input.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "engine/core/names.hpp"

namespace silo {
namespace {

using nlohmann::json;

// Builds the tree like nlohmann's own DOM parser, checking as it goes. Throws JsonInputError.
class StrictBuilder {
public:
    json root;

    bool null() { return put(nullptr); }
    bool boolean(bool b) { return put(b); }
    bool number_integer(json::number_integer_t v) { return put(v); }
    bool number_unsigned(json::number_unsigned_t v) { return put(v); }
    bool number_float(json::number_float_t v, const std::string& text) {
        // strtod gives 0 (or a denormal) for a nonzero number below the smallest double.
        if (v == 0.0 && text.find_first_of("123456789") < text.find_first_of("eE"))
            fail("'" + where() + "' = " + shortened_number(text) +
                 ": out of range (so small that it reads as 0)");
        return put(v);
    }
    bool string(std::string& s) { return put(std::move(s)); }
    bool binary(json::binary_t& b) { return put(json::binary(std::move(b))); }
    bool start_object(std::size_t) { return open(json::object()); }
    bool start_array(std::size_t) { return open(json::array()); }
    bool key(std::string& k) {
        if (!keys_.back().insert(k).second) {
            path_.back() = k;
            fail("duplicate key '" + where() + "' (each key may appear once in an object)");
        }
        path_.back() = k;
        pending_key_ = std::move(k);
        return true;
    }
    bool end_object() { return close(); }
    bool end_array() { return close(); }
    bool parse_error(std::size_t, const std::string& token, const json::exception& e) {
        if (e.id == 406)  // number overflow
            fail("'" + where() + "' = " + shortened_number(token) +
                 ": out of range (numbers must be below about 1.8e308)");
        std::string what = e.what();
        if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string::npos)
            what = what.substr(what.find("] ") + 2);
        fail(printable(what, 300));
    }

private:
    [[noreturn]] static void fail(const std::string& message) { throw JsonInputError(message); }

    std::string where() const {
        std::string w;
        for (std::size_t k = 0; k < path_.size(); ++k) {
            if (stack_[k]->is_array()) {
                // The innermost array is reading its next element; an outer one holds the
                // element being read as its last.
                const std::size_t n = stack_[k]->size();
                w += "[" + std::to_string(k + 1 == path_.size() ? n : n - 1) + "]";
            } else {
                w += (w.empty() ? "" : ".") + printable(path_[k], 80);
            }
        }
        return w.empty() ? "(top level)" : w;
    }

    bool put(json&& value) {
        place(std::move(value));
        return true;
    }

    json* place(json&& value) {
        if (stack_.empty()) {
            root = std::move(value);
            return &root;
        }
        json& parent = *stack_.back();
        if (parent.is_array()) {
            parent.push_back(std::move(value));
            return &parent.back();
        }
        json& slot = parent[pending_key_];
        slot = std::move(value);
        return &slot;
    }

    bool open(json&& empty) {
        if (stack_.size() >= kMaxJsonDepth)
            fail("'" + where() + "': nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        json* node = place(std::move(empty));
        // Children of an array go into the array after this one closes: the pointer stays valid.
        stack_.push_back(node);
        keys_.emplace_back();
        path_.emplace_back();
        return true;
    }

    bool close() {
        stack_.pop_back();
        keys_.pop_back();
        path_.pop_back();
        return true;
    }

    std::vector<json*> stack_;
    std::vector<std::set<std::string>> keys_;
    std::vector<std::string> path_;  // key or index within each open container
    std::string pending_key_;
};

}  // namespace

std::string shortened_number(std::string_view text) {
    constexpr std::size_t kShown = 24;
    if (text.size() <= kShown) return printable(text);
    return printable(text.substr(0, 12)) + "..." + printable(text.substr(text.size() - 6)) + " (" +
           std::to_string(text.size()) + " characters)";
}

json parse_json_strictly(std::string_view text) {
    StrictBuilder builder;
    json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true);
    return std::move(builder.root);
}

json read_json_strictly(const std::filesystem::path& path) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > kMaxJsonFileBytes)
        throw JsonInputError("is " + std::to_string(size) + " bytes; a JSON input may have at most " +
                             std::to_string(kMaxJsonFileBytes));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw JsonInputError(std::string("cannot be read: ") + std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw JsonInputError(std::string("cannot be read: ") + std::strerror(errno));
    return parse_json_strictly(text.str());
}

}  // namespace silo
