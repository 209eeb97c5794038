// A checkpoint with a valid checksum may still declare impossible sizes (a mutated or crafted
// file): it is refused naming the file, never allocated (docs/security.md, rule 5). The files are
// built here byte by byte in the layout engine/io/checkpoint.cpp reads, with FNV-1a-64 sums.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "engine/io/checkpoint.hpp"
#include "tests/common/temp_dir.hpp"

namespace {

struct Bytes {
    std::vector<char> b;
    template <class T>
    void put(const T& v) {
        const char* p = reinterpret_cast<const char*>(&v);
        b.insert(b.end(), p, p + sizeof(T));
    }
    void put_zeros(std::size_t n) { b.insert(b.end(), n, '\0'); }
};

std::uint64_t fnv1a(const std::vector<char>& bytes) {
    std::uint64_t h = 1469598103934665603ULL;
    for (char c : bytes) {
        h ^= static_cast<unsigned char>(c);
        h *= 1099511628211ULL;
    }
    return h;
}

Bytes header(std::uint32_t version) {
    Bytes f;
    for (char c : std::string("SILOCKPT")) f.put(c);
    f.put(version);
    return f;
}

std::string finish(Bytes f, const std::string& path) {
    f.put(fnv1a(f.b));
    std::ofstream(path, std::ios::binary).write(f.b.data(), static_cast<std::streamsize>(f.b.size()));
    return path;
}

// Version 2, no particles but `lists` neighbour-list counts, with the given list capacity.
std::string v2_with_capacity(const std::string& path, int capacity, std::uint64_t lists) {
    Bytes f = header(2);
    f.put(std::uint64_t{0});                  // config text
    f.put(std::uint64_t{0});                  // runs
    f.put(1e-5);                              // dt
    f.put(0.0);                               // skin
    f.put(std::int64_t{0});                   // step
    f.put(false);                             // forces_valid
    for (int k = 0; k < 15; ++k) f.put(std::uint64_t{0});  // x ... ref_end1, q, run, status, exit_step, wall_history
    f.put(capacity);
    f.put(lists);                             // count: `lists` zeros
    f.put_zeros(lists * sizeof(int));
    f.put(lists);                             // reverse_count
    f.put_zeros(lists * sizeof(int));
    for (int k = 0; k < 3; ++k) f.put(std::uint64_t{0});  // partner, history, reverse_slot
    f.put(std::int64_t{0});                   // rebuilds
    f.put_zeros(sizeof(silo::DriverProgress));
    return finish(f, path);
}

// Version 3 whose zstd frame header declares 32 GiB of content (the header alone: magic, a
// descriptor with an 8-byte content size and the single-segment flag, the size).
std::string v3_declaring(const std::string& path, std::uint64_t bytes) {
    Bytes f = header(3);
    f.put(std::uint32_t{0xFD2FB528});
    f.put(static_cast<unsigned char>(0xE0));
    f.put(bytes);
    f.put_zeros(16);
    return finish(f, path);
}

void expect_refused(const std::string& path, const std::string& words) {
    try {
        silo::read_checkpoint_state(path);
        ADD_FAILURE() << "read without an error";
    } catch (const std::runtime_error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(path), std::string::npos) << what;
        EXPECT_NE(what.find(words), std::string::npos) << what;
    }
}

TEST(HostileCheckpoint, AListCapacityThatSizesTerabytesIsRefusedByName) {
    silo::test::TempDir dir("ckpt_hostile");
    expect_refused(v2_with_capacity(dir.sub("capacity.ckpt"), 1 << 30, 1000), "inconsistent neighbour lists");
}

TEST(HostileCheckpoint, AnOrdinaryCapacityOfNoParticlesReads) {
    silo::test::TempDir dir("ckpt_hostile");
    const silo::SimState s = silo::read_checkpoint_state(v2_with_capacity(dir.sub("ok.ckpt"), 16, 0));
    EXPECT_TRUE(s.x.empty());
}

TEST(HostileCheckpoint, AFrameDeclaringFarMoreThanItHoldsIsRefusedByName) {
    silo::test::TempDir dir("ckpt_hostile");
    expect_refused(v3_declaring(dir.sub("frame.ckpt"), 32ull << 30), "bad compressed frame");
}

// A state whose checksum is right may still hold a NaN or an infinity (a crafted file, memory
// damaged before the write): a run continued from it would step NaN through every neighbour's
// forces, or bin a particle into a cell index of NaN. It is refused at load, naming the file,
// the particle and the array; the same state without the bad value reads.
const std::string kRodState = std::string(SILO_SOURCE_DIR) + "/bench/states/rods3.3_n2000_seed1.ckpt";

std::string written_with(const std::string& path, const std::function<void(silo::SimState&)>& damage) {
    silo::SimState s = silo::read_checkpoint_state(kRodState);
    damage(s);
    silo::write_checkpoint(path, s, silo::DriverProgress{}, "{}");
    return path;
}

TEST(HostileCheckpoint, ANanPositionIsRefusedByName) {
    silo::test::TempDir dir("ckpt_hostile");
    expect_refused(written_with(dir.sub("x.ckpt"), [](silo::SimState& s) { s.x[7].z = std::nan(""); }),
                   "holds a non-finite position of particle 7");
}

TEST(HostileCheckpoint, NonFiniteVelocitiesMomentaAndOrientationsAreRefusedByName) {
    silo::test::TempDir dir("ckpt_hostile");
    expect_refused(written_with(dir.sub("v.ckpt"), [](silo::SimState& s) { s.v[0].x = INFINITY; }),
                   "non-finite velocity of particle 0");
    expect_refused(written_with(dir.sub("L.ckpt"), [](silo::SimState& s) { s.L[1999].y = -INFINITY; }),
                   "non-finite angular momentum of particle 1999");
    expect_refused(written_with(dir.sub("q.ckpt"), [](silo::SimState& s) { s.q[5].w = std::nan(""); }),
                   "non-finite orientation of particle 5");
    expect_refused(written_with(dir.sub("F.ckpt"), [](silo::SimState& s) { s.F[3].z = std::nan(""); }),
                   "non-finite force of particle 3");
}

TEST(HostileCheckpoint, TheSameStateWithFiniteValuesReads) {
    silo::test::TempDir dir("ckpt_hostile");
    const silo::SimState s = silo::read_checkpoint_state(
        written_with(dir.sub("ok.ckpt"), [](silo::SimState& state) { state.x[7].z += 1e-9; }));
    EXPECT_EQ(s.x.size(), 2000u);
}

}  // namespace
