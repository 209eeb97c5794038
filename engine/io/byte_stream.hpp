// Byte streams of the checkpoint format: plain values and vectors in native layout, and
// "shuffled" vectors of doubles, stored byte plane by byte plane (every value's first byte, then
// every value's second byte, ...). Positions, velocities and forces of one packing share their
// sign, exponent and leading mantissa bytes, so the planes of the high bytes are nearly constant
// and the compressor that follows (zstd) shrinks them to almost nothing; the same idea as HDF5's
// shuffle filter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace silo {

class ByteWriter {
public:
    template <class T>
    void pod(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const char* p = reinterpret_cast<const char*>(&v);
        buf.insert(buf.end(), p, p + sizeof(T));
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        pod<std::uint64_t>(v.size());
        const char* p = reinterpret_cast<const char*>(v.data());
        buf.insert(buf.end(), p, p + v.size() * sizeof(T));
    }
    // T made of doubles only (double, Vec3, Quat).
    template <class T>
    void shuffled(const std::vector<T>& v) {
        static_assert(sizeof(T) % sizeof(double) == 0);
        pod<std::uint64_t>(v.size());
        const std::size_t values = v.size() * (sizeof(T) / sizeof(double));
        const unsigned char* p = reinterpret_cast<const unsigned char*>(v.data());
        const std::size_t start = buf.size();
        buf.resize(start + values * sizeof(double));
        for (std::size_t b = 0; b < sizeof(double); ++b)
            for (std::size_t k = 0; k < values; ++k) buf[start + b * values + k] = static_cast<char>(p[k * sizeof(double) + b]);
    }
    void str(const std::string& s) {
        pod<std::uint64_t>(s.size());
        buf.insert(buf.end(), s.begin(), s.end());
    }
    std::vector<char> buf;
};

class ByteReader {
public:
    ByteReader(const char* data, std::size_t begin, std::size_t end, std::string path)
        : data_(data), pos_(begin), end_(end), path_(std::move(path)) {}
    template <class T>
    void pod(T& v) {
        need(sizeof(T));
        std::memcpy(&v, data_ + pos_, sizeof(T));
        pos_ += sizeof(T);
    }
    template <class T>
    void vec(std::vector<T>& v) {
        const std::uint64_t n = count(sizeof(T));
        v.resize(n);
        std::memcpy(v.data(), data_ + pos_, n * sizeof(T));
        pos_ += n * sizeof(T);
    }
    template <class T>
    void shuffled(std::vector<T>& v) {
        const std::uint64_t n = count(sizeof(T));
        v.resize(n);
        const std::size_t values = n * (sizeof(T) / sizeof(double));
        unsigned char* p = reinterpret_cast<unsigned char*>(v.data());
        for (std::size_t b = 0; b < sizeof(double); ++b)
            for (std::size_t k = 0; k < values; ++k) p[k * sizeof(double) + b] = static_cast<unsigned char>(data_[pos_ + b * values + k]);
        pos_ += values * sizeof(double);
    }
    void str(std::string& s) {
        const std::uint64_t n = count(1);
        s.assign(data_ + pos_, n);
        pos_ += n;
    }
    bool at_end() const { return pos_ == end_; }
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("checkpoint '" + path_ + "' " + what);
    }

private:
    // Reads an element count and checks that its bytes are there (no overflow of n * size).
    std::uint64_t count(std::size_t size) {
        std::uint64_t n = 0;
        pod(n);
        if (n > (end_ - pos_) / size) fail("is truncated");
        return n;
    }
    void need(std::size_t n) const {
        if (n > end_ - pos_) fail("is truncated");
    }
    const char* data_;
    std::size_t pos_;
    std::size_t end_;
    std::string path_;
};

}  // namespace silo
