#include "engine/io/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace silo {
namespace {

constexpr char kMagic[8] = {'S', 'I', 'L', 'O', 'C', 'K', 'P', 'T'};
// 2: neighbour lists stored compacted (count[i] entries per particle, not `capacity`): a
// 10k-rod state takes about half the space. 1 (padded lists) is still read.
constexpr std::uint32_t kVersion = 2;

std::uint64_t fnv1a(const std::vector<char>& bytes, std::size_t n) {
    std::uint64_t h = 1469598103934665603ULL;
    for (std::size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(bytes[i]);
        h *= 1099511628211ULL;
    }
    return h;
}

class ByteWriter {
public:
    template <class T>
    void pod(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const char* p = reinterpret_cast<const char*>(&v);
        buf.insert(buf.end(), p, p + sizeof(T));
    }
    // Member by member into zeroed bytes (the same layout as the raw struct, which the reader
    // takes): the padding after its bool would otherwise carry stack garbage, and two equal
    // runs would write different files.
    void pod(const DriverProgress& d) {
        char raw[sizeof(DriverProgress)] = {};
        const auto put = [&raw](std::size_t offset, const auto& member) { std::memcpy(raw + offset, &member, sizeof(member)); };
        put(offsetof(DriverProgress, exits_logged), d.exits_logged);
        put(offsetof(DriverProgress, next_snapshot), d.next_snapshot);
        put(offsetof(DriverProgress, last_exit_step), d.last_exit_step);
        put(offsetof(DriverProgress, fill_energy_risen), d.fill_energy_risen);
        put(offsetof(DriverProgress, wall_seconds), d.wall_seconds);
        put(offsetof(DriverProgress, file_extent), d.file_extent);
        buf.insert(buf.end(), raw, raw + sizeof(raw));
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        pod<std::uint64_t>(v.size());
        const char* p = reinterpret_cast<const char*>(v.data());
        buf.insert(buf.end(), p, p + v.size() * sizeof(T));
    }
    void str(const std::string& s) {
        pod<std::uint64_t>(s.size());
        buf.insert(buf.end(), s.begin(), s.end());
    }
    // The used slots of every particle's lists, in order (the rest of `capacity` is unused).
    void lists(const SimState& s) {
        vec(s.count);
        vec(s.reverse_count);
        std::vector<int> partner, reverse_slot;
        std::vector<Vec3> history;
        for (std::size_t i = 0; i < s.count.size(); ++i) {
            const std::size_t base = i * static_cast<std::size_t>(s.capacity);
            for (int k = 0; k < s.count[i]; ++k) {
                partner.push_back(s.partner[base + k]);
                history.push_back(s.history[base + k]);
            }
            for (int k = 0; k < s.reverse_count[i]; ++k) reverse_slot.push_back(s.reverse_slot[base + k]);
        }
        vec(partner);
        vec(history);
        vec(reverse_slot);
    }
    std::vector<char> buf;
};

class ByteReader {
public:
    ByteReader(const std::vector<char>& b, std::size_t end, std::string path)
        : buf_(b), end_(end), path_(std::move(path)) {}
    template <class T>
    void pod(T& v) {
        need(sizeof(T));
        std::memcpy(&v, buf_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
    }
    template <class T>
    void vec(std::vector<T>& v) {
        std::uint64_t n = 0;
        pod(n);
        need(n * sizeof(T));
        v.resize(n);
        std::memcpy(v.data(), buf_.data() + pos_, n * sizeof(T));
        pos_ += n * sizeof(T);
    }
    void str(std::string& s) {
        std::uint64_t n = 0;
        pod(n);
        need(n);
        s.assign(buf_.data() + pos_, n);
        pos_ += n;
    }
    void lists(SimState& s) {
        vec(s.count);
        vec(s.reverse_count);
        std::vector<int> partner, reverse_slot;
        std::vector<Vec3> history;
        vec(partner);
        vec(history);
        vec(reverse_slot);
        const std::size_t slots = s.count.size() * static_cast<std::size_t>(s.capacity);
        s.partner.assign(slots, 0);
        s.history.assign(slots, zero3());
        s.reverse_slot.assign(slots, 0);
        std::size_t used = 0, rused = 0;
        for (std::size_t i = 0; i < s.count.size(); ++i) {
            const std::size_t base = i * static_cast<std::size_t>(s.capacity);
            if (s.count[i] < 0 || s.count[i] > s.capacity || s.reverse_count[i] < 0 || s.reverse_count[i] > s.capacity ||
                used + s.count[i] > partner.size() || rused + s.reverse_count[i] > reverse_slot.size())
                throw std::runtime_error("checkpoint '" + path_ + "' has inconsistent neighbour lists");
            for (int k = 0; k < s.count[i]; ++k, ++used) {
                s.partner[base + k] = partner[used];
                s.history[base + k] = history[used];
            }
            for (int k = 0; k < s.reverse_count[i]; ++k, ++rused) s.reverse_slot[base + k] = reverse_slot[rused];
        }
        if (used != partner.size() || used != history.size() || rused != reverse_slot.size())
            throw std::runtime_error("checkpoint '" + path_ + "' has inconsistent neighbour lists");
        if (s.capacity == 0 && s.count.empty()) s.partner.clear(), s.history.clear(), s.reverse_slot.clear();
    }

private:
    void need(std::size_t n) const {
        if (pos_ + n > end_) throw std::runtime_error("checkpoint '" + path_ + "' is truncated");
    }
    const std::vector<char>& buf_;
    std::size_t pos_ = sizeof(kMagic) + sizeof(std::uint32_t);
    std::size_t end_;
    std::string path_;
};

// One field list for both directions keeps writer and reader in step.
template <class IO>
void fields(IO& io, auto& s, auto& d, std::uint32_t version = kVersion) {
    io.vec(s.runs);
    io.pod(s.dt);
    io.pod(s.skin);
    io.pod(s.step);
    io.pod(s.forces_valid);
    io.vec(s.x);
    io.vec(s.v);
    io.vec(s.L);
    io.vec(s.F);
    io.vec(s.T);
    io.vec(s.axis);
    io.vec(s.omega);
    io.vec(s.exit_velocity);
    io.vec(s.ref_end0);
    io.vec(s.ref_end1);
    io.vec(s.q);
    io.vec(s.run);
    io.vec(s.status);
    io.vec(s.exit_step);
    io.vec(s.wall_history);
    io.pod(s.capacity);
    if (version >= 2) {
        io.lists(s);
    } else {
        io.vec(s.count);
        io.vec(s.partner);
        io.vec(s.reverse_count);
        io.vec(s.reverse_slot);
        io.vec(s.history);
    }
    io.pod(s.rebuilds);
    io.pod(d);
}

void write_all_synced(const std::string& path, const std::vector<char>& bytes) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw std::runtime_error("cannot write checkpoint '" + path + "': " + std::strerror(errno));
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (w < 0) {
            const std::string why = std::strerror(errno);
            ::close(fd);
            throw std::runtime_error("cannot write checkpoint '" + path + "': " + why);
        }
        done += static_cast<std::size_t>(w);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0)
        throw std::runtime_error("cannot sync checkpoint '" + path + "': " + std::strerror(errno));
}

}  // namespace

void write_checkpoint(const std::string& path, const SimState& s, const DriverProgress& d,
                      const std::string& config_json) {
    ByteWriter w;
    w.buf.insert(w.buf.end(), kMagic, kMagic + sizeof(kMagic));
    w.pod(kVersion);
    w.str(config_json);
    fields(w, s, d);
    const std::uint64_t sum = fnv1a(w.buf, w.buf.size());
    w.pod(sum);
    const std::string tmp = path + ".tmp";
    write_all_synced(tmp, w.buf);
    std::filesystem::rename(tmp, path);
    // Make the rename itself durable.
    const std::string dir = std::filesystem::path(path).parent_path().string();
    const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

void read_checkpoint(const std::string& path, SimState& s, DriverProgress& d,
                     std::string& config_json) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open checkpoint '" + path + "'");
    std::vector<char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t head = sizeof(kMagic) + sizeof(std::uint32_t);
    if (buf.size() < head + sizeof(std::uint64_t) || std::memcmp(buf.data(), kMagic, sizeof(kMagic)) != 0)
        throw std::runtime_error("'" + path + "' is not a silo checkpoint");
    std::uint32_t version = 0;
    std::memcpy(&version, buf.data() + sizeof(kMagic), sizeof(version));
    if (version < 1 || version > kVersion)
        throw std::runtime_error("checkpoint '" + path + "' has version " + std::to_string(version) +
                                 ", this silo reads versions 1 to " + std::to_string(kVersion));
    const std::size_t body = buf.size() - sizeof(std::uint64_t);
    std::uint64_t stored = 0;
    std::memcpy(&stored, buf.data() + body, sizeof(stored));
    if (stored != fnv1a(buf, body))
        throw std::runtime_error("checkpoint '" + path + "' is corrupt (checksum mismatch)");
    ByteReader r(buf, body, path);
    r.str(config_json);
    fields(r, s, d, version);
}

}  // namespace silo
