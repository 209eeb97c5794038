// The per-run HDF5 file (run.h5) and its XDMF sidecar (run.xdmf) for ParaView.
//
// Layout:
//   /                       attributes: config (resolved config, JSON text), silo_version
//   /particle               attributes: radius, half_axis, volume, mass, equivalent_diameter
//   /exits/particle  int64[n]     id of the particle that left
//   /exits/time      double[n]    s since the start of the protocol
//   /exits/mass      double[n]    kg
//   /exits/velocity  double[n,3]  m/s at the crossing of z = 0
//   /timeseries/<column> double[n]  one extendible dataset per column (time first)
//   /snapshots/NNNNNN       attributes: time, step; datasets:
//       id int64[n], position/velocity/axis/angular_velocity double[n,3]
//       contacts/i int32[m], contacts/j int32[m] (partner index into this snapshot's
//       particles, or a WallId < 0), contacts/point double[m,3], contacts/force double[m,3]
//       (force on particle i)
// All growing datasets are chunked and deflate-compressed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/contact_record.hpp"
#include "engine/physics/vec3.hpp"

namespace silo {

struct ExitRecord {
    std::int64_t particle;
    double time;
    double mass;
    Vec3 velocity;
};

struct Snapshot {
    double time = 0.0;
    std::int64_t step = 0;
    std::vector<std::int64_t> id;
    std::vector<Vec3> position, velocity, axis, angular_velocity;
    std::vector<ContactRecord> contacts;
};

struct ParticleAttributes {
    double radius, half_axis, volume, mass, equivalent_diameter;
};

// Counts of what a run file holds; stored in checkpoints so that a resumed run can cut the file
// back to exactly the state of the checkpoint before appending again.
struct RunFileExtent {
    std::int64_t exits = 0;
    std::int64_t timeseries_rows = 0;
    std::int64_t snapshots = 0;
};

class RunFileWriter {
public:
    // Creates a new file (fails if it exists). columns: names of the time-series columns.
    static RunFileWriter create(const std::string& path, const std::string& config_json,
                                const ParticleAttributes& particle,
                                const std::vector<std::string>& columns);
    // Reopens an existing file and truncates everything beyond `keep` (resume).
    static RunFileWriter reopen(const std::string& path, const RunFileExtent& keep);

    RunFileWriter(RunFileWriter&&) noexcept;
    RunFileWriter& operator=(RunFileWriter&&) noexcept;
    RunFileWriter(const RunFileWriter&) = delete;
    ~RunFileWriter();

    void append_exits(const std::vector<ExitRecord>& exits);
    void append_timeseries(const std::vector<double>& row);  // one value per column
    void write_snapshot(const Snapshot& s);
    void flush();
    RunFileExtent extent() const;
    // Rewrites the XDMF sidecar (path with .h5 replaced by .xdmf) listing every snapshot as a
    // temporal collection of poly-vertex particles with their vectors as attributes.
    void write_xdmf() const;

private:
    struct Impl;
    explicit RunFileWriter(Impl* impl);
    Impl* impl_ = nullptr;
};

// Reading back (analysis, coarse graining, tests).
class RunFileReader {
public:
    explicit RunFileReader(const std::string& path);
    ~RunFileReader();
    RunFileReader(const RunFileReader&) = delete;

    std::string config_json() const;
    ParticleAttributes particle() const;
    std::vector<ExitRecord> exits() const;
    std::vector<std::string> timeseries_columns() const;
    std::vector<double> timeseries(const std::string& column) const;
    std::int64_t snapshot_count() const;
    Snapshot snapshot(std::int64_t index) const;  // with contacts
    std::vector<double> snapshot_times() const;

private:
    long long file_ = -1;  // hid_t
};

}  // namespace silo
