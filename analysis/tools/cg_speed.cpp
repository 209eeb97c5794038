// Timing of the coarse graining of one synthetic snapshot: 10k particles with about 30k contacts
// (L/d = 3.3 rods of PHYSICS.md) onto the default 40 x 120 (r, z) grid, on one core.
// Not built by default:
//   cmake --build build --target cg_speed && build/analysis/cg_speed
// or, without CMake, from the repository root:
//   g++ -std=c++20 -O2 -fopenmp -I. -I/usr/include/eigen3 analysis/tools/cg_speed.cpp
//       analysis/coarse_graining.cpp analysis/cg_kernel.cpp analysis/cg_fields.cpp analysis/cg_reference.cpp
//       -o /tmp/cg_speed && /tmp/cg_speed

#include "analysis/coarse_graining.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <random>
#include <tuple>
#include <vector>

using silo::analysis::CgContact;
using silo::analysis::CgOptions;
using silo::analysis::CgParticle;
using silo::analysis::CgSnapshot;

namespace {

// A jittered simple cubic packing at phi ~ 0.55 filling the silo from the bottom, contacts to
// the +x, +y, +z lattice neighbours and bottom-wall contacts under the first layer.
CgSnapshot synthetic_snapshot(int particles) {
    const double volume = 518.7e-9, mass = 620.0 * volume, radius = 0.095;
    const double spacing = std::cbrt(volume / 0.55);
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> jitter(-0.05 * spacing, 0.05 * spacing);
    std::normal_distribution<double> gauss(0.0, 1.0);

    CgSnapshot s{1.0, {}, {}};
    std::map<std::tuple<int, int, int>, int> index;
    const int half = static_cast<int>(radius / spacing);
    for (int k = 0; static_cast<int>(s.particles.size()) < particles; ++k)
        for (int i = -half; i <= half; ++i)
            for (int j = -half; j <= half; ++j) {
                const double x = i * spacing, y = j * spacing;
                if (std::hypot(x, y) > radius - 0.5 * spacing) continue;
                if (static_cast<int>(s.particles.size()) == particles) continue;
                Eigen::Vector3d axis(gauss(rng), gauss(rng), gauss(rng));
                index[{i, j, k}] = static_cast<int>(s.particles.size());
                s.particles.push_back({static_cast<long>(s.particles.size()),
                                       {x + jitter(rng), y + jitter(rng), (k + 0.5) * spacing + jitter(rng)},
                                       {0.01 * gauss(rng), 0.01 * gauss(rng), -0.05 + 0.01 * gauss(rng)},
                                       axis.normalized(), volume, mass});
            }
    for (const auto& [key, a] : index) {
        const auto [i, j, k] = key;
        for (const auto& next : {std::tuple{i + 1, j, k}, std::tuple{i, j + 1, k}, std::tuple{i, j, k + 1}}) {
            const auto it = index.find(next);
            if (it == index.end()) continue;
            const Eigen::Vector3d branch = s.particles[a].x - s.particles[it->second].x;
            s.contacts.push_back({a, it->second, 0.5 * (s.particles[a].x + s.particles[it->second].x),
                                  -0.01 * branch / branch.norm()});
        }
        if (k == 0) {
            const Eigen::Vector3d& x = s.particles[a].x;
            s.contacts.push_back({a, -1, {x.x(), x.y(), 0.0}, {0.0, 0.0, 0.05}});
        }
    }
    return s;
}

}  // namespace

int main() {
    const CgSnapshot snapshot = synthetic_snapshot(10000);
    CgOptions options;
    options.d_star = 9.97e-3;
    std::printf("particles %zu, contacts %zu, grid %d x %d, w = %.2f mm, cutoff = %.2f mm\n",
                snapshot.particles.size(), snapshot.contacts.size(), options.grid.nr,
                options.grid.nz, 1e3 * options.kernel_width(), 1e3 * options.cutoff_distance());

    const CgSnapshot& full = snapshot;
    CgSnapshot particles_only = snapshot;
    particles_only.contacts.clear();
    silo::analysis::CoarseGrainer grain(options);  // reused workspace, as over a time window
    // Wall time and the thread's CPU time (the latter is what one core costs when the machine is
    // shared and the thread has to wait for it).
    const auto cpu_ms = [] {
        timespec t{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
        return 1e3 * t.tv_sec + 1e-6 * t.tv_nsec;
    };
    const auto time = [&](const char* label, auto&& run) {
        std::vector<double> wall, cpu;
        for (int repeat = 0; repeat < 21; ++repeat) {
            const double c0 = cpu_ms();
            const auto t0 = std::chrono::steady_clock::now();
            const auto& fields = run();
            const auto t1 = std::chrono::steady_clock::now();
            cpu.push_back(cpu_ms() - c0);
            wall.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
            if (fields.packing_fraction.empty()) std::printf("empty\n");
        }
        std::sort(wall.begin(), wall.end());
        std::sort(cpu.begin(), cpu.end());
        std::printf("%-38s wall min %5.1f median %5.1f ms | cpu min %5.1f median %5.1f ms\n", label,
                    wall.front(), wall[wall.size() / 2], cpu.front(), cpu[cpu.size() / 2]);
    };
    silo::analysis::CgFields fields;
    time("CoarseGrainer, particles + contacts", [&]() -> const silo::analysis::CgFields& { grain(full, fields); return fields; });
    time("CoarseGrainer, particles only", [&]() -> const silo::analysis::CgFields& { grain(particles_only, fields); return fields; });
    time("coarse_grain(), particles + contacts", [&] { return silo::analysis::coarse_grain(full, options); });
}
