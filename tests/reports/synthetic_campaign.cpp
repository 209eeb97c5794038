#include "synthetic_campaign.hpp"

#include <hdf5.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "db/campaign_db.hpp"
#include "engine/io/run_file.hpp"
#include "engine/physics/shape.hpp"

namespace silo::reports::testing {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool is_sphere(double aspect_ratio) { return aspect_ratio <= 1.0; }
double sphero_diameter(double aspect_ratio) { return is_sphere(aspect_ratio) ? 0.0099 : 0.020 / aspect_ratio; }

json run_params(const SyntheticShape& shape, double D_mm, double f_hz, int seed) {
    json particles = is_sphere(shape.aspect_ratio)
                         ? json{{"shape", "sphere"}, {"diameter", 0.0099}, {"density", 620.0}, {"count", 600}}
                         : json{{"shape", "spherocylinder"}, {"aspect_ratio", shape.aspect_ratio}, {"length", 0.020}, {"density", 620.0},
                                {"count", 600}};
    // Nested under "run", as the campaign runner stores the resolved config.
    const json config = {{"particles", particles},
                         {"silo", {{"diameter", 0.19}, {"orifice_diameter", 1e-3 * D_mm}, {"rotation_hz", f_hz}}},
                         {"time", {{"snapshot_interval", 0.05}}},
                         {"seed", seed}};
    // The campaign runner's analysis settings sit beside "run".
    const json analysis = {{"flow_rate", {{"start_mass_fraction", 0.1}, {"end_mass_fraction", 0.4}}}};
    return {{"kind", D_mm > 0 ? "discharge" : "fill"}, {"run", config}, {"analysis", analysis}};
}

// Q (kg/s): Beverloo in D for every shape, times a rotation factor with a minimum near 0.2 Hz
// for rods (deeper for longer rods) and a slight rise for spheres.
double model_q(double aspect_ratio, double D_mm, double f) {
    const double d_star = synthetic_d_star_mm(aspect_ratio);
    const double base = 0.58 * 0.6 * 620 * std::sqrt(9.8) * std::pow(std::max(1e-3 * (D_mm - 1.4 * d_star), 1e-4), 2.5);
    if (is_sphere(aspect_ratio)) return base * (1 + 0.04 * f);
    const double depth = 0.25 + 0.2 * (aspect_ratio - 2.5);
    return base * (1 - depth * f / (f + 0.05) + 0.15 * f);
}

void write_attribute(hid_t object, const char* name, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attribute = H5Acreate2(object, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attribute, H5T_NATIVE_DOUBLE, &value);
    H5Aclose(attribute);
    H5Sclose(space);
}

void write_dataset(hid_t file, const std::string& path, std::vector<hsize_t> dims, const std::vector<double>& values) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t set = H5Dcreate2(file, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(set);
    H5Sclose(space);
}

// A CG file in the layout of analysis/cg_output.cpp: /grid/r, /grid/z, /frame_NNNN/<field>
// [nz][nr]. A funnel at f = 0 (flow only near the axis), mass flow under rotation.
void write_cg_file(const fs::path& path, double f, const std::vector<double>& times) {
    const int nr = 20, nz = 60;
    const double R = 0.095, z_max = 0.36;
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t grid = H5Gcreate2(file, "grid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<double> r(nr), z(nz);
    for (int i = 0; i < nr; ++i) r[i] = (i + 0.5) * R / nr;
    for (int i = 0; i < nz; ++i) z[i] = (i + 0.5) * z_max / nz;
    H5Gclose(grid);
    write_dataset(file, "/grid/r", {nr}, r);
    write_dataset(file, "/grid/z", {nz}, z);
    for (int k = 0; k < static_cast<int>(times.size()); ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "/frame_%04d", k);
        const hid_t group = H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        write_attribute(group, "time", times[k]);
        H5Gclose(group);
        const double top = 0.3 - 0.05 * k;
        std::vector<double> phi(nr * nz), vr(nr * nz), vz(nr * nz), ozz(nr * nz), s(nr * nz);
        for (int iz = 0; iz < nz; ++iz)
            for (int ir = 0; ir < nr; ++ir) {
                const int n = iz * nr + ir;
                const double x = r[ir] / R;
                phi[n] = z[iz] < top ? 0.58 - 0.1 * std::exp(-x * x / 0.05) : 0.0;
                const double speed = f > 0 ? 0.05 : 0.12 * std::exp(-x * x / 0.04);
                vz[n] = phi[n] > 0 ? -speed : 0.0;
                vr[n] = phi[n] > 0 ? -0.01 * x : 0.0;
                ozz[n] = phi[n] > 0 ? 0.4 + 0.2 * (1 - x) : 0.0;
                s[n] = phi[n] > 0 ? 0.5 + 0.3 * x : 0.0;
            }
        const std::string g = name;
        write_dataset(file, g + "/packing_fraction", {nz, nr}, phi);
        write_dataset(file, g + "/velocity_r", {nz, nr}, vr);
        write_dataset(file, g + "/velocity_z", {nz, nr}, vz);
        write_dataset(file, g + "/orientation_zz", {nz, nr}, ozz);
        write_dataset(file, g + "/nematic_order", {nz, nr}, s);
    }
    H5Fclose(file);
}

// A run file with two snapshots: a packed column, then one a third discharged.
void write_run_file(const fs::path& path, const SyntheticShape& shape, double D_mm, double f) {
    const double d = sphero_diameter(shape.aspect_ratio), a = is_sphere(shape.aspect_ratio) ? 0.0 : 0.020 - d;
    const ShapeProperties p = spherocylinder_properties(d, a, 620.0);
    const json config = run_params(shape, D_mm, f, 1).at("run");
    RunFileWriter writer = RunFileWriter::create(path.string(), config.dump(),
                                                 {p.radius, p.half_axis, p.volume, p.mass, p.equivalent_diameter}, {"time"});
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int k = 0; k < 2; ++k) {
        Snapshot s;
        s.time = 2.0 * k;
        s.step = 2000000 * k;
        const int count = k == 0 ? 900 : 600;
        for (int i = 0; i < count; ++i) {
            const double angle = 3.14159 * u(rng), radius = 0.09 * std::sqrt(0.5 * (u(rng) + 1));
            s.id.push_back(i);
            s.position.push_back({radius * std::cos(angle), radius * std::sin(angle), 0.01 + 0.15 * (0.5 * (u(rng) + 1))});
            s.velocity.push_back({0.0, 0.0, -0.05 * (k + 1)});
            Vec3 axis{u(rng), u(rng), u(rng)};
            const double norm = std::sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z) + 1e-12;
            s.axis.push_back({axis.x / norm, axis.y / norm, axis.z / norm});
            s.angular_velocity.push_back({0.0, 0.0, 0.0});
        }
        writer.write_snapshot(s);
    }
    writer.flush();
}

}  // namespace

double synthetic_d_star_mm(double aspect_ratio) {
    const double d = sphero_diameter(aspect_ratio), a = is_sphere(aspect_ratio) ? 0.0 : 0.020 - d;
    return 1e3 * spherocylinder_properties(d, a, 620.0).equivalent_diameter;
}

void build_synthetic_campaign(const fs::path& dir, const SyntheticCampaign& spec) {
    fs::create_directories(dir / "runs");
    db::CampaignDb database = db::CampaignDb::open(dir / "campaign.db");
    database.set_campaign({spec.name, json{{"name", spec.name}}, "test", "localhost", {}, {}});

    std::vector<db::TaskSpec> tasks;
    std::vector<const SyntheticShape*> order;  // finished shapes first: claims go in insertion order
    for (const SyntheticShape& s : spec.shapes)
        if (!spec.unfinished_shapes.count(s.label)) order.push_back(&s);
    for (const SyntheticShape& s : spec.shapes)
        if (spec.unfinished_shapes.count(s.label)) order.push_back(&s);
    int shape_index = 0;
    for (const SyntheticShape* s : order) {
        ++shape_index;
        for (int seed = 1; seed <= spec.seeds; ++seed) {
            db::TaskSpec fill;
            fill.id = "fill-" + std::to_string(shape_index) + "-" + std::to_string(seed);
            fill.kind = db::TaskKind::fill;
            fill.params = run_params(*s, 0, 0, seed);
            fill.point = {s->label, s->aspect_ratio, 0.0, 0.0, seed};
            tasks.push_back(fill);
            for (double D : spec.orifices_mm)
                for (double f : spec.frequencies_hz) {
                    db::TaskSpec t;
                    char id[96];
                    std::snprintf(id, sizeof id, "dis-%d-%g-%g-%d", shape_index, D, f, seed);
                    t.id = id;
                    t.kind = db::TaskKind::discharge;
                    t.params = run_params(*s, D, f, seed);
                    t.point = {s->label, s->aspect_ratio, D, f, seed};
                    t.depends_on = fill.id;
                    t.max_attempts = 1;
                    t.run_dir = std::string("runs/") + id;
                    tasks.push_back(t);
                }
        }
    }
    database.upsert_tasks(tasks);

    std::mt19937 rng(spec.noise_seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    int unfinished_claimed = 0;
    while (auto task = database.claim_next("test-worker")) {
        if (task->kind == db::TaskKind::fill) {
            database.complete(task->id, "test-worker", {});
            continue;
        }
        if (spec.unfinished_shapes.count(task->point.shape)) {
            // One stays running, one fails, the rest stay pending.
            if (unfinished_claimed++ == 1) database.fail(task->id, "test-worker", "synthetic failure: <bad & \"worse\">");
            if (unfinished_claimed >= 2) break;
            continue;
        }
        const double D = task->point.orifice_mm, f = task->point.rotation_hz;
        const double d_star = synthetic_d_star_mm(task->point.aspect_ratio);
        db::TaskOutput out;
        if (f == 0.0 && D / d_star < kSyntheticClogBelow) {
            out.result.classification = "permanent_clog";
            out.result.exits = 10;
        } else {
            const double q = model_q(task->point.aspect_ratio, D, f) * (1 + 0.03 * noise(rng));
            out.result.q_kg_s = q;
            out.result.q_err_kg_s = 0.02 * q;
            out.result.classification = "continuous";
            out.result.window_begin = 2.0;
            out.result.window_end = 20.0;
            out.result.exits = 5000;
        }
        if (spec.orifice_averages) {
            const double g = f / (f + 0.05);
            const double rod = is_sphere(task->point.aspect_ratio) ? 0.0 : 1.0;
            const auto jitter = [&](double v) { return v * (1 + 0.01 * noise(rng)); };
            out.orifice_averages = {{"phi", jitter(0.5 + 0.03 * f), 0.002},
                                    {"v_z", jitter(-0.5 * (1 - 0.3 * rod * g)), 0.01},
                                    {"p_k", jitter(-40.0 - 10 * f), 1.0},
                                    {"O_zz", jitter(0.34 + rod * (0.25 - 0.15 * g)), 0.01},
                                    {"O_rr", jitter(0.33 + rod * (0.1 * g - 0.12)), 0.01},
                                    {"O_tt", jitter(0.33 - rod * 0.13), 0.01},
                                    {"S", jitter(0.4 + rod * (0.2 - 0.1 * g + 0.05 * f)), 0.01}};
        }
        if (spec.aeff_profiles) {
            const double reach = f > 0 ? 0.7 : 1.2;  // the accelerating region shrinks under rotation
            for (int b = 0; b < 20; ++b) {
                const double z = 0.125 + 0.25 * b;
                out.aeff_profile.push_back({z, -std::exp(-z / reach), 100});
            }
        }
        if (task->point.shape == spec.artifacts_shape && std::abs(D - spec.artifacts_orifice_mm) < 1e-9 && task->point.seed == 1) {
            if (f != spec.frequencies_hz.back()) {
                const fs::path cg = fs::path("runs") / (task->id + "_cg.h5");
                const bool first = f == spec.frequencies_hz.front() && !spec.first_row_cg_times.empty();
                write_cg_file(dir / cg, f, first ? spec.first_row_cg_times : spec.cg_times);
                out.artifacts.push_back(db::describe_artifact("cg_fields", dir, cg));
            } else {
                // As `silo cg RUN_DIR` leaves it: cg_fields.h5 beside run.h5, not in the database.
                write_cg_file(dir / "runs" / "cg_fields.h5", f, spec.cg_times);
                const fs::path run = fs::path("runs") / (task->id + "_run.h5");
                write_run_file(dir / run, SyntheticShape{task->point.shape, task->point.aspect_ratio}, D, f);
                out.artifacts.push_back(db::describe_artifact("run_file", dir, run));
            }
        }
        if (spec.extra_artifacts)
            for (const auto& [kind, path] : spec.extra_artifacts(dir, task->point))
                out.artifacts.push_back(db::describe_artifact(kind, dir, path));
        if (!database.complete(task->id, "test-worker", out)) throw std::runtime_error("complete refused");
    }
}

}  // namespace silo::reports::testing
