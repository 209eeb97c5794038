// RunFileReader: reading run.h5 back (analysis, coarse graining, tests).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "engine/io/run_file.hpp"
#include "engine/io/run_file_internal.hpp"

namespace silo {

using namespace run_file_internal;

static_assert(sizeof(hid_t) == sizeof(long long), "RunFileReader stores a hid_t as long long");

namespace {

std::string number_text(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

// A snapshot's time picks the snapshots of a window and orders frames: a finite number.
double read_snapshot_time(hid_t group, const std::string& path) {
    const double time = read_scalar_attribute<double>(group, path, "time");
    if (!std::isfinite(time))
        throw std::runtime_error("run file " + file_name_of(group) + ": attribute " + attribute_path(path, "time") +
                                 " is " + number_text(time) + ", expected a finite time");
    return time;
}

// A particle's position, velocity, axis and angular velocity place it in the cells of a grid and
// sum into its fields: a NaN or an infinity is a damaged or hostile file (no run writes one: a run
// that blows up stops as failed), named with its row and value rather than skipped or summed.
void require_finite_rows(hid_t file, const std::string& dataset, const std::vector<Vec3>& rows) {
    for (std::size_t k = 0; k < rows.size(); ++k) {
        const Vec3& v = rows[k];
        if (std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) continue;
        throw std::runtime_error("run file " + file_name_of(file) + ": dataset " + dataset + " row " +
                                 std::to_string(k) + " is (" + number_text(v.x) + ", " + number_text(v.y) + ", " +
                                 number_text(v.z) + "), expected finite numbers");
    }
}

}  // namespace

RunFileReader::RunFileReader(const std::string& path) {
    QuietErrors quiet;
    file_ = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), -1, "cannot open run file",
                  path);
}

RunFileReader::~RunFileReader() {
    QuietErrors quiet;
    if (file_ >= 0) H5Fclose(file_);
}

std::string RunFileReader::config_json() const {
    QuietErrors quiet;
    return read_string_attribute(file_, "/", "config");
}

ParticleAttributes RunFileReader::particle() const {
    QuietErrors quiet;
    Handle group = open_group(file_, kParticleGroup);
    // Sizes and masses divide and size grids downstream: each finite and > 0 (a sphere's
    // half_axis is 0).
    auto read = [&](const char* name) {
        const double value = read_scalar_attribute<double>(group, kParticleGroup, name);
        const bool may_be_zero = std::string(name) == "half_axis";
        if (!std::isfinite(value) || value < 0 || (value == 0 && !may_be_zero))
            throw std::runtime_error("run file " + file_name_of(file_) + ": attribute " +
                                     attribute_path(kParticleGroup, name) + " is " + number_text(value) +
                                     ", expected a finite number " + (may_be_zero ? ">= 0" : "> 0"));
        return value;
    };
    return ParticleAttributes{read(kParticleAttributes[0]), read(kParticleAttributes[1]),
                              read(kParticleAttributes[2]), read(kParticleAttributes[3]),
                              read(kParticleAttributes[4])};
}

std::vector<ExitRecord> RunFileReader::exits() const {
    QuietErrors quiet;
    const auto particle = read_table<std::int64_t>(file_, kExitsGroup + "/particle");
    const auto time = read_table<double>(file_, kExitsGroup + "/time");
    const auto mass = read_table<double>(file_, kExitsGroup + "/mass");
    const auto velocity = read_table<Vec3>(file_, kExitsGroup + "/velocity");
    const std::size_t n = particle.size();
    if (time.size() != n || mass.size() != n || velocity.size() != n)
        throw std::runtime_error("run file " + file_name_of(file_) + ": the datasets of " +
                                 kExitsGroup + " differ in length");
    std::vector<ExitRecord> exits(n);
    for (std::size_t k = 0; k < n; ++k) exits[k] = {particle[k], time[k], mass[k], velocity[k]};
    return exits;
}

std::vector<std::string> RunFileReader::timeseries_columns() const {
    QuietErrors quiet;
    Handle group = open_group(file_, kTimeseriesGroup);
    return read_strings(group, kTimeseriesGroup, "columns");
}

std::vector<double> RunFileReader::timeseries(const std::string& column) const {
    const std::vector<std::string> columns = timeseries_columns();
    QuietErrors quiet;
    if (std::find(columns.begin(), columns.end(), column) == columns.end())
        throw std::runtime_error("run file " + file_name_of(file_) + ": no time-series column '" +
                                 column + "'");
    return read_table<double>(file_, column_path(column));
}

std::int64_t RunFileReader::snapshot_count() const {
    QuietErrors quiet;
    return snapshot_group_count(file_);
}

Snapshot RunFileReader::snapshot(std::int64_t index) const {
    const std::int64_t count = snapshot_count();
    QuietErrors quiet;
    if (index < 0 || index >= count)
        throw std::out_of_range("run file " + file_name_of(file_) + ": snapshot " +
                                std::to_string(index) + " does not exist (" +
                                std::to_string(count) + " snapshots)");
    const std::string path = snapshot_path(index);
    Snapshot s;
    {
        Handle group = open_group(file_, path);
        s.time = read_snapshot_time(group, path);
        s.step = read_scalar_attribute<std::int64_t>(group, path, "step");
    }
    s.id = read_table<std::int64_t>(file_, path + "/id");
    s.position = read_table<Vec3>(file_, path + "/position");
    s.velocity = read_table<Vec3>(file_, path + "/velocity");
    s.axis = read_table<Vec3>(file_, path + "/axis");
    s.angular_velocity = read_table<Vec3>(file_, path + "/angular_velocity");
    // One row per particle in every table of the snapshot: readers index them all by one k.
    for (const auto& [name, rows] : {std::pair{"position", s.position.size()}, {"velocity", s.velocity.size()},
                                     {"axis", s.axis.size()}, {"angular_velocity", s.angular_velocity.size()}})
        if (rows != s.id.size())
            throw std::runtime_error("run file " + file_name_of(file_) + ": " + path + "/" + name + " has " +
                                     std::to_string(rows) + " rows, " + path + "/id " +
                                     std::to_string(s.id.size()));
    for (const auto& [name, rows] : {std::pair{"position", &s.position},
                                     {"velocity", &s.velocity},
                                     {"axis", &s.axis},
                                     {"angular_velocity", &s.angular_velocity}})
        require_finite_rows(file_, path + "/" + name, *rows);

    const std::string contacts = path + "/contacts";
    const auto i = read_table<int>(file_, contacts + "/i");
    const auto j = read_table<int>(file_, contacts + "/j");
    const auto point = read_table<Vec3>(file_, contacts + "/point");
    const auto force = read_table<Vec3>(file_, contacts + "/force");
    if (j.size() != i.size() || point.size() != i.size() || force.size() != i.size())
        throw std::runtime_error("run file " + file_name_of(file_) + ": the datasets of " +
                                 contacts + " differ in length");
    // Partners index this snapshot's particles (or name a wall): checked before anyone indexes.
    const auto n = static_cast<long long>(s.id.size());
    for (std::size_t k = 0; k < i.size(); ++k)
        if (i[k] < 0 || i[k] >= n || j[k] < kWallRim || j[k] >= n)
            throw std::runtime_error("run file " + file_name_of(file_) + ": contact " + std::to_string(k) + " of " +
                                     contacts + " joins " + std::to_string(i[k]) + " and " + std::to_string(j[k]) +
                                     ", not particles of the " + std::to_string(n) + " in the snapshot");
    s.contacts.resize(i.size());
    for (std::size_t k = 0; k < i.size(); ++k) s.contacts[k] = {i[k], j[k], point[k], force[k]};
    return s;
}

std::vector<double> RunFileReader::snapshot_times() const {
    const std::int64_t count = snapshot_count();
    QuietErrors quiet;
    std::vector<double> times;
    for (std::int64_t k = 0; k < count; ++k) {
        const std::string path = snapshot_path(k);
        Handle group = open_group(file_, path);
        times.push_back(read_snapshot_time(group, path));
    }
    return times;
}

}  // namespace silo
