// RunFileWriter: creating run.h5, appending to it, cutting it back to a checkpoint's extent.
#include <filesystem>
#include <iterator>
#include <memory>
#include <set>
#include <stdexcept>
#include <utility>

#include "engine/io/run_file.hpp"
#include "engine/io/run_file_internal.hpp"
#include "engine/version.hpp"

namespace silo {

using namespace run_file_internal;

namespace {

void validate_columns(const std::vector<std::string>& columns) {
    if (columns.empty())
        throw std::invalid_argument("run file: at least one time-series column (time) is needed");
    std::set<std::string> seen;
    for (const std::string& column : columns) {
        if (column.empty() || column == "." || column.find('/') != std::string::npos)
            throw std::invalid_argument("run file: invalid time-series column name '" + column +
                                        "'");
        if (!seen.insert(column).second)
            throw std::invalid_argument("run file: duplicate time-series column '" + column + "'");
    }
}

void validate_snapshot(const Snapshot& s) {
    const std::size_t n = s.id.size();
    if (s.position.size() != n || s.velocity.size() != n || s.axis.size() != n ||
        s.angular_velocity.size() != n)
        throw std::invalid_argument("run file: snapshot arrays differ in length from id");
    const int particles = static_cast<int>(n);
    for (const ContactRecord& c : s.contacts)
        if (c.i < 0 || c.i >= particles || c.j >= particles)
            throw std::invalid_argument("run file: snapshot contact (" + std::to_string(c.i) +
                                        ", " + std::to_string(c.j) +
                                        ") refers to a particle outside the snapshot");
}

void write_root_attributes(hid_t file, const std::string& config_json) {
    write_string_attribute(file, "/", "config", config_json);
    write_string_attribute(file, "/", "silo_version", kSiloVersion);
}

void write_particle_group(hid_t file, const ParticleAttributes& particle) {
    Handle group = create_group(file, kParticleGroup);
    const double values[] = {particle.radius, particle.half_axis, particle.volume, particle.mass,
                             particle.equivalent_diameter};
    for (std::size_t k = 0; k < std::size(values); ++k)
        write_scalar_attribute(group, kParticleGroup, kParticleAttributes[k], values[k]);
}

}  // namespace

struct RunFileWriter::Impl {
    std::string path;
    Handle file;  // declared before the tables, so it is closed after them
    Table exit_particle, exit_time, exit_mass, exit_velocity;
    std::vector<std::string> column_names;
    std::vector<Table> columns;  // in column_names order
    std::int64_t snapshots = 0;

    void create_exit_tables() {
        create_group(file, kExitsGroup);
        exit_particle = create_table<std::int64_t>(file, kExitsGroup + "/particle", 0);
        exit_time = create_table<double>(file, kExitsGroup + "/time", 0);
        exit_mass = create_table<double>(file, kExitsGroup + "/mass", 0);
        exit_velocity = create_table<Vec3>(file, kExitsGroup + "/velocity", 0);
    }

    // The column order is kept in an attribute: HDF5 lists links by name, not by creation.
    void create_timeseries(const std::vector<std::string>& names) {
        Handle group = create_group(file, kTimeseriesGroup);
        write_string_list_attribute(group, kTimeseriesGroup, "columns", names);
        column_names = names;
        for (const std::string& name : names)
            columns.push_back(create_table<double>(file, column_path(name), 0));
    }

    void open_tables() {
        exit_particle = open_table(file, kExitsGroup + "/particle");
        exit_time = open_table(file, kExitsGroup + "/time");
        exit_mass = open_table(file, kExitsGroup + "/mass");
        exit_velocity = open_table(file, kExitsGroup + "/velocity");
        {
            Handle group = open_group(file, kTimeseriesGroup);
            column_names = read_strings(group, kTimeseriesGroup, "columns");
        }
        columns.clear();
        for (const std::string& name : column_names)
            columns.push_back(open_table(file, column_path(name)));
    }

    std::vector<const Table*> exit_tables() const {
        return {&exit_particle, &exit_time, &exit_mass, &exit_velocity};
    }
};

namespace {

// Cuts one table back to `keep` rows, refusing if it holds fewer (the checkpoint would then
// describe data this file never received).
void cut_back(const Table& table, std::int64_t keep, const std::string& file_path) {
    const hsize_t rows = row_count(table);
    if (static_cast<hsize_t>(keep) > rows)
        throw std::runtime_error("run file " + file_path + ": cannot resume at " +
                                 std::to_string(keep) + " rows of " + table.path + ", it holds " +
                                 std::to_string(rows));
    if (static_cast<hsize_t>(keep) < rows) truncate_rows(table, static_cast<hsize_t>(keep));
}

void delete_snapshots_from(hid_t file, std::int64_t keep, const std::string& file_path) {
    const std::vector<std::int64_t> indices = snapshot_indices(file);
    std::int64_t kept = 0;
    for (std::int64_t index : indices) {
        if (index < keep) {
            ++kept;
            continue;
        }
        const std::string path = snapshot_path(index);
        check(H5Ldelete(file, path.c_str(), H5P_DEFAULT), file, "cannot delete", path);
    }
    // The snapshots are numbered from 0 without gaps, so exactly `keep` must remain.
    if (kept != keep)
        throw std::runtime_error("run file " + file_path + ": cannot resume at " +
                                 std::to_string(keep) + " snapshots, it holds only " +
                                 std::to_string(kept) + " of them");
}

void write_snapshot_groups(hid_t file, const std::string& path, const Snapshot& s) {
    Handle group = create_group(file, path);
    write_scalar_attribute(group, path, "time", s.time);
    write_scalar_attribute(group, path, "step", s.step);
    write_table(file, path + "/id", s.id);
    write_table(file, path + "/position", s.position);
    write_table(file, path + "/velocity", s.velocity);
    write_table(file, path + "/axis", s.axis);
    write_table(file, path + "/angular_velocity", s.angular_velocity);

    const std::string contacts = path + "/contacts";
    create_group(file, contacts);
    std::vector<int> i, j;
    std::vector<Vec3> point, force;
    for (const ContactRecord& c : s.contacts) {
        i.push_back(c.i);
        j.push_back(c.j);
        point.push_back(c.point);
        force.push_back(c.force);
    }
    write_table(file, contacts + "/i", i);
    write_table(file, contacts + "/j", j);
    write_table(file, contacts + "/point", point);
    write_table(file, contacts + "/force", force);
}

}  // namespace

RunFileWriter::RunFileWriter(Impl* impl) : impl_(impl) {}
RunFileWriter::RunFileWriter(RunFileWriter&& other) noexcept
    : impl_(std::exchange(other.impl_, nullptr)) {}
RunFileWriter& RunFileWriter::operator=(RunFileWriter&& other) noexcept {
    if (this != &other) {
        QuietErrors quiet;
        delete impl_;
        impl_ = std::exchange(other.impl_, nullptr);
    }
    return *this;
}
RunFileWriter::~RunFileWriter() {
    QuietErrors quiet;
    delete impl_;  // closes every handle
}

RunFileWriter RunFileWriter::create(const std::string& path, const std::string& config_json,
                                    const ParticleAttributes& particle,
                                    const std::vector<std::string>& columns) {
    QuietErrors quiet;
    validate_columns(columns);
    if (std::filesystem::exists(path))
        throw std::runtime_error("run file " + path +
                                 " already exists; finished results are never overwritten");
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    // H5F_ACC_EXCL also guards against a file appearing since the check above.
    impl->file = Handle(
        check(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), -1, "cannot create run file", path));
    try {
        write_root_attributes(impl->file, config_json);
        write_particle_group(impl->file, particle);
        impl->create_exit_tables();
        impl->create_timeseries(columns);
        create_group(impl->file, kSnapshotsGroup);
        check(H5Fflush(impl->file, H5F_SCOPE_LOCAL), impl->file, "cannot flush", path);
    } catch (...) {
        impl.reset();  // close before removing the half-made file
        std::error_code ignored;
        std::filesystem::remove(path, ignored);
        throw;
    }
    return RunFileWriter(impl.release());
}

RunFileWriter RunFileWriter::reopen(const std::string& path, const RunFileExtent& keep) {
    QuietErrors quiet;
    if (keep.exits < 0 || keep.timeseries_rows < 0 || keep.snapshots < 0)
        throw std::invalid_argument("run file " + path + ": negative extent to resume at");
    if (!std::filesystem::exists(path))
        throw std::runtime_error("run file " + path + " does not exist; cannot resume it");
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    impl->file = Handle(check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), -1, "cannot open run file", path));
    impl->open_tables();
    for (const Table* table : impl->exit_tables()) cut_back(*table, keep.exits, path);
    for (const Table& column : impl->columns) cut_back(column, keep.timeseries_rows, path);
    delete_snapshots_from(impl->file, keep.snapshots, path);
    impl->snapshots = keep.snapshots;
    check(H5Fflush(impl->file, H5F_SCOPE_LOCAL), impl->file, "cannot flush", path);
    return RunFileWriter(impl.release());
}

void RunFileWriter::append_exits(const std::vector<ExitRecord>& exits) {
    QuietErrors quiet;
    std::vector<std::int64_t> particle;
    std::vector<double> time, mass;
    std::vector<Vec3> velocity;
    for (const ExitRecord& e : exits) {
        particle.push_back(e.particle);
        time.push_back(e.time);
        mass.push_back(e.mass);
        velocity.push_back(e.velocity);
    }
    append_rows(impl_->exit_particle, particle);
    append_rows(impl_->exit_time, time);
    append_rows(impl_->exit_mass, mass);
    append_rows(impl_->exit_velocity, velocity);
}

void RunFileWriter::append_timeseries(const std::vector<double>& row) {
    QuietErrors quiet;
    if (row.size() != impl_->columns.size())
        throw std::invalid_argument("run file " + impl_->path + ": time-series row has " +
                                    std::to_string(row.size()) + " values for " +
                                    std::to_string(impl_->columns.size()) + " columns");
    for (std::size_t k = 0; k < row.size(); ++k) append_rows(impl_->columns[k], &row[k], 1);
}

void RunFileWriter::write_snapshot(const Snapshot& s) {
    QuietErrors quiet;
    validate_snapshot(s);
    const std::string path = snapshot_path(impl_->snapshots);
    try {
        write_snapshot_groups(impl_->file, path, s);
    } catch (...) {
        // Leave no partial snapshot behind, so the next one can take its number.
        if (H5Lexists(impl_->file, path.c_str(), H5P_DEFAULT) > 0)
            H5Ldelete(impl_->file, path.c_str(), H5P_DEFAULT);
        throw;
    }
    ++impl_->snapshots;
}

void RunFileWriter::flush() {
    QuietErrors quiet;
    check(H5Fflush(impl_->file, H5F_SCOPE_LOCAL), impl_->file, "cannot flush", impl_->path);
}

RunFileExtent RunFileWriter::extent() const {
    QuietErrors quiet;
    RunFileExtent e;
    e.exits = static_cast<std::int64_t>(row_count(impl_->exit_particle));
    e.timeseries_rows = static_cast<std::int64_t>(row_count(impl_->columns.front()));
    e.snapshots = impl_->snapshots;
    return e;
}

void RunFileWriter::write_xdmf() const {
    QuietErrors quiet;
    write_xdmf_sidecar(impl_->file, impl_->path, impl_->snapshots);
}

}  // namespace silo
