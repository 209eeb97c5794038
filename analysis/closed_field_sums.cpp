// The closed field sums' files: see closed_field_sums.hpp.
#include "analysis/closed_field_sums.hpp"

#include <stdexcept>
#include <string>

#include "analysis/field_bins.hpp"
#include "engine/io/sealed_file.hpp"

namespace silo::analysis {

namespace {

constexpr std::uint32_t kFormatVersion = 1;
constexpr SealedKind kSumsFile = {{'S', 'I', 'L', 'O', 'S', 'U', 'M', 'S'}, "field sums file", 1, kFormatVersion, 1};
// Far more windows or bins than any run has (max_bins is at most 1000): a count above it is
// not a state this code wrote.
constexpr std::uint32_t kMaxKept = 1 << 16;

// What a file holds: the sums (put_field_sums), then whose they are.
std::vector<char> payload_of(ClosedKey key, const CgAverager& sums) {
    ByteWriter w;
    put_field_sums(w, sums);
    w.pod(static_cast<std::int32_t>(key.kind));
    w.pod(static_cast<std::int32_t>(key.index));
    return w.buf;
}

}  // namespace

ClosedFieldSums::ClosedFieldSums(std::filesystem::path dir) : dir_(std::move(dir)) {}

std::filesystem::path ClosedFieldSums::path_of(ClosedKey key) const {
    const char* what = key.kind == ClosedKind::window ? "field_window_" : "field_bin_";
    return dir_ / (what + std::to_string(key.index) + kClosedSumsExtension);
}

void ClosedFieldSums::keep(ClosedKey key, const CgAverager& sums) {
    if (!in_files()) throw std::logic_error("ClosedFieldSums::keep: no folder for the files");
    const std::vector<char> payload = payload_of(key, sums);
    std::filesystem::create_directories(dir_);
    write_sealed_file(path_of(key).string(), kSumsFile, kFormatVersion, payload);
    digests_[key] = fnv1a(payload.data(), payload.size());
}

CgAverager ClosedFieldSums::load(ClosedKey key, const CgOptions& options) const {
    const std::string path = path_of(key).string();
    const auto digest = digests_.find(key);
    if (digest == digests_.end()) throw std::logic_error("ClosedFieldSums::load: " + path + " was never kept");
    const SealedFile file = read_sealed_file(path, kSumsFile);
    if (fnv1a(file.payload.data(), file.payload.size()) != digest->second)
        throw std::runtime_error("field sums file '" + path +
                                 "' holds other sums than the checkpoint recorded (written by another run?)");
    ByteReader r(file.payload.data(), 0, file.payload.size(), path);
    CgAverager sums(options);
    get_field_sums(r, sums);
    std::int32_t kind = 0, index = 0;
    r.pod(kind);
    r.pod(index);
    if (kind != static_cast<std::int32_t>(key.kind) || index != key.index) r.fail("holds the sums of another window");
    if (!r.at_end()) r.fail("has bytes after its sums");
    return sums;
}

void ClosedFieldSums::save(ByteWriter& w) const {
    w.pod(static_cast<std::uint32_t>(digests_.size()));
    for (const auto& [key, digest] : digests_) {
        w.pod(static_cast<std::uint8_t>(key.kind));
        w.pod(static_cast<std::int32_t>(key.index));
        w.pod(digest);
    }
}

void ClosedFieldSums::restore(ByteReader& r) {
    std::uint32_t n = 0;
    r.pod(n);
    if (n > kMaxKept) r.fail("lists more closed field sums than any run has");
    if (n > 0 && !in_files()) r.fail("lists closed field sums in files, but this analysis keeps none");
    std::map<ClosedKey, std::uint64_t> digests;
    for (std::uint32_t k = 0; k < n; ++k) {
        std::uint8_t kind = 0;
        std::int32_t index = 0;
        std::uint64_t digest = 0;
        r.pod(kind);
        r.pod(index);
        r.pod(digest);
        if (kind > static_cast<std::uint8_t>(ClosedKind::bin) || index < 0)
            r.fail("lists closed field sums of no window");
        if (!digests.emplace(ClosedKey{static_cast<ClosedKind>(kind), index}, digest).second)
            r.fail("lists closed field sums twice");
    }
    digests_ = std::move(digests);
}

void ClosedFieldSums::check_files(const CgOptions& options) const {
    for (const auto& [key, digest] : digests_) (void)load(key, options);
}

void ClosedFieldSums::remove_files() const {
    std::error_code ignored;  // one already gone is what was wanted
    for (const auto& [key, digest] : digests_) std::filesystem::remove(path_of(key), ignored);
}

}  // namespace silo::analysis
