// The compact checkpoint (version 3) against the complete state it stands for:
//  - an older (version 2) file of a settled 2000-rod packing still loads, and written again as
//    version 3 it comes back with every physical array, the derived axis and angular velocity,
//    the lists' reference and every nonzero pair history bit for bit, and the lists themselves
//    (rebuilt on load at the listing the reference records), in under a third of the bytes;
//  - stepping a disturbed packing on from the reloaded state (lists rebuilt on load) gives the
//    same bits, rebuild count included, as stepping on without the checkpoint;
//  - a flipped byte or a truncated file is refused with a message naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/backend.hpp"
#include "engine/io/checkpoint.hpp"
#include "validation/state_compare.hpp"
#include "tests/common/temp_dir.hpp"

using namespace silo;
namespace fs = std::filesystem;
using silo::test::TempDir;

namespace {

const std::string kRodState = std::string(SILO_SOURCE_DIR) + "/bench/states/rods3.3_n2000_seed1.ckpt";


template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

#define EXPECT_SAME(a, b, field) EXPECT_TRUE(same_bits((a).field, (b).field)) << #field " differs"

// The particle fields and the step (validation::compare_states), and what the compact format
// derives or keeps beside them: axis, angular velocity and the rebuild counter.
void expect_same_physics(const SimState& a, const SimState& b) {
    const validation::StateDifference d = validation::compare_states(a, b, false);
    EXPECT_EQ(d.values, 0) << validation::describe(d);
    EXPECT_EQ(a.rebuilds, b.rebuilds);
    EXPECT_SAME(a, b, axis);
    EXPECT_SAME(a, b, omega);
}

// Every pair (i, j) with a nonzero tangential history, with its bits.
std::map<std::pair<int, int>, Vec3> histories(const SimState& s) {
    std::map<std::pair<int, int>, Vec3> out;
    for (std::size_t i = 0; i < s.count.size(); ++i)
        for (int k = 0; k < s.count[i]; ++k) {
            const Vec3 h = s.history[i * s.capacity + k];
            if (h.x != 0.0 || h.y != 0.0 || h.z != 0.0 || std::signbit(h.x) || std::signbit(h.y) || std::signbit(h.z))
                out[{static_cast<int>(i), s.partner[i * s.capacity + k]}] = h;
        }
    return out;
}

void expect_same_histories(const SimState& a, const SimState& b) {
    const auto ha = histories(a), hb = histories(b);
    ASSERT_EQ(ha.size(), hb.size());
    for (const auto& [pair, h] : ha) {
        const auto it = hb.find(pair);
        ASSERT_NE(it, hb.end()) << "pair " << pair.first << "-" << pair.second << " lost its history";
        EXPECT_EQ(std::memcmp(&h, &it->second, sizeof(Vec3)), 0) << "pair " << pair.first << "-" << pair.second;
    }
}

}  // namespace

TEST(CompactCheckpoint, OlderVersionLoadsAndComesBackExactlyInAThirdOfTheBytes) {
    TempDir tmp;
    const SimState v2 = read_checkpoint_state(kRodState);
    ASSERT_GT(v2.capacity, 0);
    ASSERT_GT(histories(v2).size(), 1000u) << "a settled packing has many contacts";
    write_checkpoint(tmp.sub("v3.ckpt"), v2, DriverProgress{}, "{}");
    const SimState v3 = read_checkpoint_state(tmp.sub("v3.ckpt"));
    expect_same_physics(v2, v3);
    EXPECT_SAME(v2, v3, ref_end0);
    EXPECT_SAME(v2, v3, ref_end1);
    expect_same_histories(v2, v3);
    // The lists rebuilt at the configuration the reference ends record are the stored lists:
    // every pair and no other (both sorted by partner, so in the same order; lists built from the
    // present positions would need twice the skin to hold them all, and would hold many more).
    std::size_t missing = 0, extra = 0;
    for (std::size_t i = 0; i < v2.count.size(); ++i) {
        for (int k = 0; k < v2.count[i]; ++k) {
            const int j = v2.partner[i * v2.capacity + k];
            bool found = false;
            for (int m = 0; m < v3.count[i] && !found; ++m) found = v3.partner[i * v3.capacity + m] == j;
            missing += !found;
        }
        extra += v3.count[i] > v2.count[i] ? v3.count[i] - v2.count[i] : 0;
    }
    EXPECT_EQ(missing, 0u);
    EXPECT_EQ(extra, 0u);
    const auto old_bytes = fs::file_size(kRodState), new_bytes = fs::file_size(tmp.sub("v3.ckpt"));
    std::printf("2000 settled rods: version 2 %ju bytes, version 3 %ju bytes (%.1f B per particle)\n",
                static_cast<std::uintmax_t>(old_bytes), static_cast<std::uintmax_t>(new_bytes),
                static_cast<double>(new_bytes) / v2.size());
    EXPECT_LT(3 * new_bytes, old_bytes);
}

TEST(CompactCheckpoint, SteppingOnFromTheReloadedStateGivesTheSameBits) {
    TempDir tmp;
    SimState s = read_checkpoint_state(kRodState);
    // Disturb the packing so that the lists are rebuilt many times in a short stretch, and open
    // the orifice under a rotating bottom: walls, rim and exits all take part.
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0.0, 0.4);
    for (auto& v : s.v) v = v + Vec3{g(rng), g(rng), g(rng)};
    for (auto& rp : s.runs) {
        rp.silo.orifice_radius = 0.02;
        rp.silo.bottom_omega = 2.0;
    }
    auto straight = make_cpu_backend(2);
    straight->upload(s);
    straight->advance(800);
    SimState mid;
    straight->download(mid);
    write_checkpoint(tmp.sub("mid.ckpt"), mid, DriverProgress{}, "{}");
    straight->advance(800);
    SimState a;
    straight->download(a);

    auto resumed = make_cpu_backend(2);
    resumed->upload(read_checkpoint_state(tmp.sub("mid.ckpt")));
    resumed->advance(800);
    SimState b;
    resumed->download(b);
    EXPECT_GT(a.rebuilds - mid.rebuilds, 3) << "the test needs rebuilds after the checkpoint";
    expect_same_physics(a, b);
    expect_same_histories(a, b);
}

TEST(CompactCheckpoint, CorruptOrTruncatedFilesAreRefusedByName) {
    TempDir tmp;
    write_checkpoint(tmp.sub("good.ckpt"), read_checkpoint_state(kRodState), DriverProgress{}, "{}");
    std::vector<char> bytes;
    {
        std::ifstream in(tmp.sub("good.ckpt"), std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const auto write = [&](const std::string& name, const std::vector<char>& b) {
        std::ofstream(tmp.sub(name), std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
        return tmp.sub(name);
    };
    std::vector<char> flipped = bytes;
    flipped[flipped.size() / 2] ^= 0x10;
    const std::vector<char> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2));
    for (const std::string& path : {write("flipped.ckpt", flipped), write("cut.ckpt", cut)}) {
        try {
            read_checkpoint_state(path);
            ADD_FAILURE() << path << " was accepted";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
}
