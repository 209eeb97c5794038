#pragma once
// The field sums of an in-run analysis that can no longer change (a named window or a time bin
// whose instants have all passed), kept as files beside the run's checkpoints instead of inside
// every one of them (docs/analysis-in-run.md, "Resume"): a checkpoint holds only the sums still
// under way and lists the closed ones by name and digest; the run's outputs are written from
// both at its end.
//
// Why a crash at any point still gives the outputs of an uninterrupted run: the bytes of a
// closed sum follow from the run's instants alone, and its file is written (temporary name,
// fsync, rename, fsync of the folder) before any checkpoint that lists it. A run resumed from a
// checkpoint written before the file holds those sums under way, adds the same instants again
// and writes the same bytes over the file; one resumed from a later checkpoint finds the file,
// and restoring checks that it holds the bytes of the digest listed. The files are removed only
// once the run's result.json is written: until then a resume may need them.

#include <compare>
#include <cstdint>
#include <filesystem>
#include <map>

#include "analysis/coarse_graining.hpp"
#include "engine/io/byte_stream.hpp"

namespace silo::analysis {

// The files' names end so (field_window_<k>.sums, field_bin_<k>.sums): campaign pack carries
// them with a paused run's checkpoint.
inline constexpr const char* kClosedSumsExtension = ".sums";

enum class ClosedKind : std::uint8_t { window = 0, bin = 1 };

struct ClosedKey {
    ClosedKind kind;
    int index;  // of the named time, or of the bin
    auto operator<=>(const ClosedKey&) const = default;
};

class ClosedFieldSums {
public:
    // dir: where the files go (the run's checkpoints folder); empty: sums are never closed into
    // files (in_files() is false) and stay in the analysis's state.
    explicit ClosedFieldSums(std::filesystem::path dir = {});
    bool in_files() const { return !dir_.empty(); }
    std::filesystem::path path_of(ClosedKey key) const;

    // Writes the sums to key's file and remembers the digest of its bytes.
    void keep(ClosedKey key, const CgAverager& sums);
    bool holds(ClosedKey key) const { return digests_.count(key) > 0; }
    const std::map<ClosedKey, std::uint64_t>& kept() const { return digests_; }
    // Key's sums read back, on the grid of `options`. Throws std::runtime_error naming the file
    // when it is missing or damaged, holds another key's sums or other bytes than those kept.
    CgAverager load(ClosedKey key, const CgOptions& options) const;

    // For the checkpoint: the keys and digests, and their inverse (which fails the reader for
    // files listed to an analysis that keeps none).
    void save(ByteWriter& w) const;
    void restore(ByteReader& r);
    void forget() { digests_.clear(); }  // for a state that lists none (its files stay)
    // Loads every file kept, so that a resume missing one fails at its start, not at its end.
    void check_files(const CgOptions& options) const;
    void remove_files() const;

private:
    std::filesystem::path dir_;
    std::map<ClosedKey, std::uint64_t> digests_;
};

}  // namespace silo::analysis
