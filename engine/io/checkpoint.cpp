#include "engine/io/checkpoint.hpp"

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <new>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/lists/list_restore.hpp"
#include "engine/io/byte_stream.hpp"
#include "engine/io/sealed_file.hpp"
#include "engine/physics/integrator.hpp"

namespace silo {
namespace {

// 3: only what cannot be recomputed, byte-shuffled and zstd-compressed, lists rebuilt on load.
// 4: version 3 followed by the in-run analyses' state; written only by runs that have one, so
// that a run without it writes the files it always did. 2 (compacted lists) and 1 (padded
// lists) are still read.
constexpr std::uint32_t kVersion = 4;
constexpr std::uint32_t kVersionWithoutAnalysis = 3;
constexpr SealedKind kCheckpoint = {{'S', 'I', 'L', 'O', 'C', 'K', 'P', 'T'}, "checkpoint", 1, kVersion, 3};
// Slots of a particle's neighbour list: lists hold the pairs within the skin, a few dozen; a
// stored capacity above this sizes n x capacity arrays for nothing.
constexpr int kMaxListCapacity = 4096;

// The bits of a XOR b: the lists' reference of an end is stored against the end's current position,
// which the loader recomputes exactly; nearby values share their high bytes, which then vanish.
Vec3 xor_bits(const Vec3& a, const Vec3& b) {
    std::uint64_t u[3], w[3];
    std::memcpy(u, &a, sizeof u);
    std::memcpy(w, &b, sizeof w);
    for (int k = 0; k < 3; ++k) u[k] ^= w[k];
    Vec3 out;
    std::memcpy(&out, u, sizeof u);
    return out;
}

// Each particle's end points from its centre and axis (the lists' reference is taken there).
void ends_of(const SimState& s, std::vector<Vec3>& e0, std::vector<Vec3>& e1) {
    e0.resize(s.x.size());
    e1.resize(s.x.size());
    for (std::size_t i = 0; i < s.x.size(); ++i) end_points(s.x[i], s.axis[i], s.runs[s.run[i]].shape.half_axis, e0[i], e1[i]);
}

bool is_zero(const Vec3& v) {
    static constexpr Vec3 zero{0.0, 0.0, 0.0};
    return std::memcmp(&v, &zero, sizeof(Vec3)) == 0;  // bits: a -0.0 history is kept as such
}

std::string number_text(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

// The padded (v1) and compacted (v2) neighbour lists of the older versions, read only.
void read_full_lists(ByteReader& io, SimState& s, std::uint32_t version) {
    if (version < 2) {
        io.vec(s.count);
        io.vec(s.partner);
        io.vec(s.reverse_count);
        io.vec(s.reverse_slot);
        io.vec(s.history);
        return;
    }
    io.vec(s.count);
    io.vec(s.reverse_count);
    std::vector<int> partner, reverse_slot;
    std::vector<Vec3> history;
    io.vec(partner);
    io.vec(history);
    io.vec(reverse_slot);
    if (s.capacity < 0 || s.capacity > kMaxListCapacity) io.fail("has inconsistent neighbour lists");
    const std::size_t slots = s.count.size() * static_cast<std::size_t>(s.capacity);
    s.partner.assign(slots, 0);
    s.history.assign(slots, zero3());
    s.reverse_slot.assign(slots, 0);
    std::size_t used = 0, rused = 0;
    for (std::size_t i = 0; i < s.count.size(); ++i) {
        const std::size_t base = i * static_cast<std::size_t>(s.capacity);
        if (s.count[i] < 0 || s.count[i] > s.capacity || s.reverse_count[i] < 0 || s.reverse_count[i] > s.capacity ||
            used + s.count[i] > partner.size() || rused + s.reverse_count[i] > reverse_slot.size())
            io.fail("has inconsistent neighbour lists");
        for (int k = 0; k < s.count[i]; ++k, ++used) {
            s.partner[base + k] = partner[used];
            s.history[base + k] = history[used];
        }
        for (int k = 0; k < s.reverse_count[i]; ++k, ++rused) s.reverse_slot[base + k] = reverse_slot[rused];
    }
    if (used != partner.size() || used != history.size() || rused != reverse_slot.size())
        io.fail("has inconsistent neighbour lists");
    if (s.capacity == 0 && s.count.empty()) s.partner.clear(), s.history.clear(), s.reverse_slot.clear();
}

// The driver's progress member by member into zeroed bytes (the layout of the raw struct, which
// the reader takes): the padding after its bool would otherwise carry stack garbage, and two
// equal runs would write different files.
void put_progress(ByteWriter& w, const DriverProgress& d) {
    char raw[sizeof(DriverProgress)] = {};
    const auto put = [&raw](std::size_t offset, const auto& member) { std::memcpy(raw + offset, &member, sizeof(member)); };
    put(offsetof(DriverProgress, exits_logged), d.exits_logged);
    put(offsetof(DriverProgress, next_snapshot), d.next_snapshot);
    put(offsetof(DriverProgress, last_exit_step), d.last_exit_step);
    put(offsetof(DriverProgress, fill_energy_risen), d.fill_energy_risen);
    put(offsetof(DriverProgress, wall_seconds), d.wall_seconds);
    put(offsetof(DriverProgress, file_extent), d.file_extent);
    w.buf.insert(w.buf.end(), raw, raw + sizeof(raw));
}

// Versions 1 and 2: every array of the state, the neighbour lists whole.
void read_full_fields(ByteReader& io, SimState& s, DriverProgress& d, std::uint32_t version) {
    io.vec(s.runs);
    io.pod(s.dt);
    io.pod(s.skin);
    io.pod(s.step);
    io.pod(s.forces_valid);
    for (std::vector<Vec3>* v : {&s.x, &s.v, &s.L, &s.F, &s.T, &s.axis, &s.omega, &s.exit_velocity, &s.ref_end0, &s.ref_end1})
        io.vec(*v);
    io.vec(s.q);
    io.vec(s.run);
    io.vec(s.status);
    io.vec(s.exit_step);
    io.vec(s.wall_history);
    io.pod(s.capacity);
    read_full_lists(io, s, version);
    io.pod(s.rebuilds);
    io.pod(d);
}

// Version 3: only what cannot be recomputed. Axis and angular velocity follow from q and L (the
// integrator derives them with the same functions after every step); exits, wall histories and
// pair histories are stored where they are not zero (a zero history is what a new contact has);
// the neighbour lists are rebuilt on load (restore_neighbor_lists). The list reference (each
// end where the lists were last built) stays, so the next rebuild comes at the same step.
void write_compact_fields(ByteWriter& io, const SimState& s, const DriverProgress& d) {
    const std::size_t n = s.x.size();
    io.vec(s.runs);
    io.pod(s.dt);
    io.pod(s.skin);
    io.pod(s.step);
    io.pod(s.forces_valid);
    for (const std::vector<Vec3>* v : {&s.x, &s.v, &s.L, &s.F, &s.T}) io.shuffled(*v);
    io.shuffled(s.q);
    io.vec(s.run);
    io.vec(s.status);
    std::vector<Vec3> e0, e1;
    ends_of(s, e0, e1);
    for (std::size_t i = 0; i < n; ++i) {
        e0[i] = xor_bits(s.ref_end0[i], e0[i]);
        e1[i] = xor_bits(s.ref_end1[i], e1[i]);
    }
    io.shuffled(e0);
    io.shuffled(e1);
    std::vector<int> exited;
    std::vector<std::int64_t> exit_step;
    std::vector<Vec3> exit_velocity;
    for (std::size_t i = 0; i < n; ++i)
        if (s.exit_step[i] >= 0 || !is_zero(s.exit_velocity[i])) {
            exited.push_back(static_cast<int>(i));
            exit_step.push_back(s.exit_step[i]);
            exit_velocity.push_back(s.exit_velocity[i]);
        }
    io.vec(exited);
    io.vec(exit_step);
    io.shuffled(exit_velocity);
    std::vector<int> wall_slot;
    std::vector<Vec3> wall_history;
    for (std::size_t w = 0; w < s.wall_history.size(); ++w)
        if (!is_zero(s.wall_history[w])) {
            wall_slot.push_back(static_cast<int>(w));
            wall_history.push_back(s.wall_history[w]);
        }
    io.vec(wall_slot);
    io.shuffled(wall_history);
    // Pairs with a tangential history, by owner (count per particle) and partner, in list order.
    std::vector<int> held(s.count.empty() ? 0 : n, 0), partner;
    std::vector<Vec3> history;
    for (std::size_t i = 0; i < s.count.size(); ++i)
        for (int k = 0; k < s.count[i]; ++k) {
            const std::size_t slot = i * static_cast<std::size_t>(s.capacity) + k;
            if (is_zero(s.history[slot])) continue;
            ++held[i];
            partner.push_back(s.partner[slot]);
            history.push_back(s.history[slot]);
        }
    io.pod(s.capacity);
    io.vec(held);
    io.vec(partner);
    io.shuffled(history);
    io.pod(s.rebuilds);
    put_progress(io, d);
}

// The runs, the step and the per-particle arrays: all of one length, each particle in a run held.
// Returns the number of particles.
std::size_t read_compact_particles(ByteReader& io, SimState& s) {
    io.vec(s.runs);
    io.pod(s.dt);
    io.pod(s.skin);
    io.pod(s.step);
    io.pod(s.forces_valid);
    for (std::vector<Vec3>* v : {&s.x, &s.v, &s.L, &s.F, &s.T}) io.shuffled(*v);
    io.shuffled(s.q);
    io.vec(s.run);
    io.vec(s.status);
    io.shuffled(s.ref_end0);  // XOR the ends, undone by derive_axes_and_ends
    io.shuffled(s.ref_end1);
    const std::size_t n = s.x.size();
    for (const std::size_t m : {s.v.size(), s.L.size(), s.F.size(), s.T.size(), s.ref_end0.size(), s.ref_end1.size(),
                                s.q.size(), s.run.size(), s.status.size()})
        if (m != n) io.fail("has arrays of different lengths");
    for (const int r : s.run)
        if (r < 0 || static_cast<std::size_t>(r) >= s.runs.size()) io.fail("names a run that it does not hold");
    return n;
}

// The exits, stored for the particles that left only.
void read_compact_exits(ByteReader& io, SimState& s, std::size_t n) {
    std::vector<int> exited;
    std::vector<std::int64_t> exit_step;
    std::vector<Vec3> exit_velocity;
    io.vec(exited);
    io.vec(exit_step);
    io.shuffled(exit_velocity);
    s.exit_step.assign(n, -1);
    s.exit_velocity.assign(n, zero3());
    if (exit_step.size() != exited.size() || exit_velocity.size() != exited.size()) io.fail("has inconsistent exits");
    for (std::size_t k = 0; k < exited.size(); ++k) {
        if (exited[k] < 0 || static_cast<std::size_t>(exited[k]) >= n) io.fail("has inconsistent exits");
        s.exit_step[exited[k]] = exit_step[k];
        s.exit_velocity[exited[k]] = exit_velocity[k];
    }
}

// The wall histories, stored for the slots that hold one only.
void read_compact_wall_histories(ByteReader& io, SimState& s, std::size_t n) {
    std::vector<int> wall_slot;
    std::vector<Vec3> wall_history;
    io.vec(wall_slot);
    io.shuffled(wall_history);
    s.wall_history.assign(n * kWallSlots, zero3());
    if (wall_history.size() != wall_slot.size()) io.fail("has inconsistent wall histories");
    for (std::size_t k = 0; k < wall_slot.size(); ++k) {
        if (wall_slot[k] < 0 || static_cast<std::size_t>(wall_slot[k]) >= s.wall_history.size())
            io.fail("has inconsistent wall histories");
        s.wall_history[wall_slot[k]] = wall_history[k];
    }
}

// The neighbour pairs that carry a tangential history, checked (partners above i, increasing).
void read_compact_lists(ByteReader& io, SimState& s, std::size_t n) {
    std::vector<int> held, partner;
    std::vector<Vec3> history;
    io.pod(s.capacity);
    io.vec(held);
    io.vec(partner);
    io.shuffled(history);
    if (s.capacity < 0 || s.capacity > kMaxListCapacity || (!held.empty() && held.size() != n) ||
        partner.size() != history.size())
        io.fail("has inconsistent neighbour lists");
    // The pairs with a history, as lists of their own (sorted by partner like every list): the
    // rebuild on load carries their histories over as a rebuild carries a live list's.
    int widest = 0;
    for (const int h : held) widest = h > widest ? h : widest;
    s.capacity = held.empty() ? 0 : (s.capacity > widest ? s.capacity : widest);
    s.count = held;
    s.partner.assign(held.size() * static_cast<std::size_t>(s.capacity), 0);
    s.history.assign(s.partner.size(), zero3());
    s.reverse_count.assign(held.size(), 0);
    s.reverse_slot.assign(s.partner.size(), 0);
    std::size_t used = 0;
    for (std::size_t i = 0; i < held.size(); ++i) {
        if (held[i] < 0 || used + held[i] > partner.size()) io.fail("has inconsistent neighbour lists");
        for (int k = 0; k < held[i]; ++k, ++used) {
            const int j = partner[used];
            if (j <= static_cast<int>(i) || static_cast<std::size_t>(j) >= n || (k > 0 && j <= partner[used - 1]))
                io.fail("has inconsistent neighbour lists");
            s.partner[i * s.capacity + k] = j;
            s.history[i * s.capacity + k] = history[used];
        }
    }
    if (used != partner.size()) io.fail("has inconsistent neighbour lists");
}

// What the compact format leaves out because it follows from the rest: body axes, angular
// velocities, and the reference ends (XORed with the ends on writing).
void derive_axes_and_ends(SimState& s, std::size_t n) {
    s.axis.resize(n);
    s.omega.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        s.axis[i] = body_axis(s.q[i]);
        s.omega[i] = angular_velocity(s.axis[i], s.L[i], inertia_of(s.runs[s.run[i]]));
    }
    std::vector<Vec3> e0, e1;
    ends_of(s, e0, e1);
    for (std::size_t i = 0; i < n; ++i) {
        s.ref_end0[i] = xor_bits(s.ref_end0[i], e0[i]);
        s.ref_end1[i] = xor_bits(s.ref_end1[i], e1[i]);
    }
}

// A state is numbers that stepping multiplies into every neighbour's forces and that the lists
// bin into cells: a NaN or an infinity, whatever the checksum says, is not a state a run wrote
// (one that blows up stops as failed before its checkpoint), and is refused naming the particle.
void require_finite_state(const ByteReader& io, const SimState& s) {
    const auto finite = [](const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
    const std::pair<const char*, const std::vector<Vec3>*> arrays[] = {
        {"position", &s.x}, {"velocity", &s.v}, {"angular momentum", &s.L}, {"force", &s.F}, {"torque", &s.T}};
    for (const auto& [name, values] : arrays)
        for (std::size_t i = 0; i < values->size(); ++i)
            if (!finite((*values)[i]))
                io.fail(std::string("holds a non-finite ") + name + " of particle " + std::to_string(i) + " (" +
                        number_text((*values)[i].x) + ", " + number_text((*values)[i].y) + ", " +
                        number_text((*values)[i].z) + ")");
    for (std::size_t i = 0; i < s.q.size(); ++i) {
        const Quat& q = s.q[i];
        if (!(std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z)))
            io.fail("holds a non-finite orientation of particle " + std::to_string(i));
    }
}

void read_compact_fields(ByteReader& io, SimState& s, DriverProgress& d) {
    const std::size_t n = read_compact_particles(io, s);
    require_finite_state(io, s);
    read_compact_exits(io, s, n);
    read_compact_wall_histories(io, s, n);
    read_compact_lists(io, s, n);
    io.pod(s.rebuilds);
    io.pod(d);
    derive_axes_and_ends(s, n);
}

// The config, the compact state, and the analysis's state where there is one.
std::vector<char> payload_of(const std::string& config_json, const SimState& s, const DriverProgress& d,
                             const std::string& analysis_state) {
    ByteWriter payload;
    payload.str(config_json);
    write_compact_fields(payload, s, d);
    if (!analysis_state.empty()) payload.str(analysis_state);
    return std::move(payload.buf);
}

}  // namespace

void write_checkpoint(const std::string& path, const SimState& s, const DriverProgress& d,
                      const std::string& config_json, const std::string& analysis_state) {
    // A checkpoint holds one step: a batch whose runs are at steps of their own is written run by
    // run (extract_run), each at its own step, and such runs resume together (make_batch).
    for (const std::int64_t offset : s.step_offset)
        if (offset != 0)
            throw std::invalid_argument("write_checkpoint: the runs of this batch are at different steps; "
                                        "write each run's own state");
    write_sealed_file(path, kCheckpoint, analysis_state.empty() ? kVersionWithoutAnalysis : kVersion,
                      payload_of(config_json, s, d, analysis_state));
}

static void read_checkpoint_unchecked(const std::string& path, SimState& s, DriverProgress& d,
                                      std::string& config_json, std::string& analysis_state) {
    analysis_state.clear();
    const SealedFile file = read_sealed_file(path, kCheckpoint);
    ByteReader r(file.payload.data(), 0, file.payload.size(), path);
    if (file.version < 3) {
        r.str(config_json);
        read_full_fields(r, s, d, file.version);
        require_finite_state(r, s);
        return;
    }
    r.str(config_json);
    read_compact_fields(r, s, d);
    if (file.version >= 4) r.str(analysis_state);
    if (!r.at_end()) r.fail("has bytes after its last field");
    restore_neighbor_lists(s);
}

// Every size in a checkpoint is checked against the bytes that hold it, but counts multiply
// (particles x list capacity): a file that still decodes to more than memory holds is refused by
// name instead of ending the program with std::bad_alloc.
void read_checkpoint(const std::string& path, SimState& s, DriverProgress& d, std::string& config_json,
                     std::string& analysis_state) {
    try {
        read_checkpoint_unchecked(path, s, d, config_json, analysis_state);
    } catch (const std::bad_alloc&) {
        s = SimState{};
        throw std::runtime_error("checkpoint '" + path + "' is corrupt (it decodes to arrays larger than memory)");
    } catch (const std::length_error&) {
        s = SimState{};
        throw std::runtime_error("checkpoint '" + path + "' is corrupt (it decodes to impossible array sizes)");
    }
}

void read_checkpoint(const std::string& path, SimState& s, DriverProgress& d, std::string& config_json) {
    std::string analysis_state;
    read_checkpoint(path, s, d, config_json, analysis_state);
}

SimState read_checkpoint_state(const std::string& path) {
    SimState s;
    DriverProgress progress;
    std::string config;
    read_checkpoint(path, s, progress, config);
    return s;
}

}  // namespace silo
