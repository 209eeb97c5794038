// Orifice averages and a_eff from run.h5 through analysis/orifice_averages.hpp.
#include "campaign/orifice_measurement.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "analysis/cg_output.hpp"
#include "analysis/coarse_graining.hpp"
#include "analysis/in_run_analysis.hpp"
#include "analysis/orifice_averages.hpp"
#include "analysis/run_snapshots.hpp"
#include "engine/io/run_file.hpp"

namespace silo::campaign {
namespace {

// No contacts: none of the orifice averages uses the contact stress, and leaving them out saves
// most of the coarse-graining time.
analysis::CgSnapshot to_cg(const Snapshot& s, const ParticleAttributes& particle) {
    return analysis::to_cg_snapshot(s, particle, false);
}

// Why a run has no orifice averages whatever its files hold, or nothing: the same for both paths.
std::optional<std::string> nothing_to_measure(const OrificeWindow& window, const OrificeAnalysisOptions& options) {
    if (!options.enabled) return "orifice analysis disabled (analysis.orifice.enabled = false)";
    if (!(window.t_end > window.t_begin)) return "no stationary window: no orifice averages";
    return std::nullopt;
}

}  // namespace

OrificeMeasurement measure_orifice(const std::filesystem::path& run_h5, const OrificeWindow& window,
                                   const OrificeAnalysisOptions& options) {
    OrificeMeasurement m;
    if (const std::optional<std::string> why = nothing_to_measure(window, options)) {
        m.note = *why;
        return m;
    }
    RunFileReader reader(run_h5.string());
    const ParticleAttributes particle = reader.particle();
    const std::vector<double> times = reader.snapshot_times();

    const analysis::OrificeRegion region{window.orifice_diameter, options.height};
    const analysis::CgOptions cg = analysis::orifice_cg_options(particle.equivalent_diameter, region);
    analysis::CoarseGrainer grain(cg);
    analysis::CgFields fields;

    analysis::AccelerationProfileOptions aeff_options;
    aeff_options.orifice_diameter = window.orifice_diameter;
    aeff_options.z_over_d_min = 0.0;
    aeff_options.z_over_d_max = options.aeff_z_over_d_max;
    aeff_options.bins = options.aeff_bins;
    analysis::AccelerationProfileBuilder aeff(aeff_options);
    // Particles that leave between two snapshots count through their exit record.
    std::vector<analysis::LeavingGrain> left;
    for (const ExitRecord& e : reader.exits()) left.push_back({static_cast<long>(e.particle), e.time, e.velocity.z});

    // The time average is the mean of the per-snapshot averages over the snapshots with
    // particles in the region, as analysis::orifice_time_average defines it; computed here one
    // snapshot at a time, because a long window does not fit in memory at once.
    double phi = 0, phi_volume = 0, v_z = 0, p_k = 0, o_rr = 0, o_tt = 0, o_zz = 0, s = 0;
    int samples = 0;
    std::optional<analysis::CgSnapshot> previous;
    for (std::size_t k = 0; k < times.size(); ++k) {
        if (times[k] < window.t_begin || times[k] >= window.t_end) continue;  // [t_begin, t_end)
        analysis::CgSnapshot snapshot = to_cg(reader.snapshot(static_cast<std::int64_t>(k)), particle);
        ++m.snapshots;
        grain(snapshot, fields);
        const analysis::OrificeAverages a = analysis::orifice_average(fields, region);
        if (a.samples > 0) {
            phi += a.phi;
            phi_volume += a.phi_volume_mean;
            v_z += a.v_z;
            p_k += a.p_k;
            o_rr += a.O_rr;
            o_tt += a.O_tt;
            o_zz += a.O_zz;
            s += a.S;
            ++samples;
        }
        if (previous) aeff.add_pair(*previous, snapshot, left);
        previous = std::move(snapshot);
    }
    if (samples == 0) {
        m.note = m.snapshots == 0 ? "no snapshot in the stationary window (time.snapshot_interval)"
                                  : "no particle above the orifice in any snapshot of the window";
        return m;
    }
    const double n = samples;
    m.measured = true;
    m.source = "snapshots";
    m.averages = {{"phi", phi / n, std::nullopt},           {"phi_volume_mean", phi_volume / n, std::nullopt},
                  {"v_z", v_z / n, std::nullopt},           {"p_k", p_k / n, std::nullopt},
                  {"O_rr", o_rr / n, std::nullopt},         {"O_tt", o_tt / n, std::nullopt},
                  {"O_zz", o_zz / n, std::nullopt},         {"S", s / n, std::nullopt}};
    if (m.snapshots >= 2) {
        const analysis::AccelerationProfile profile = aeff.result();
        for (std::size_t b = 0; b < profile.z_over_d.size(); ++b)
            if (profile.count[b] > 0)
                m.aeff_profile.push_back({profile.z_over_d[b], profile.mean[b] / window.gravity,
                                          static_cast<int64_t>(profile.count[b])});
    }
    if (samples < m.snapshots)
        m.note = std::to_string(m.snapshots - samples) + " of " + std::to_string(m.snapshots) +
                 " snapshots had no particle above the orifice";
    return m;
}

OrificeMeasurement measure_orifice_in_run(const std::filesystem::path& analysis_h5, const OrificeWindow& window,
                                          const OrificeAnalysisOptions& options, int blocks) {
    OrificeMeasurement m;
    m.source = "in-run";
    if (const std::optional<std::string> why = nothing_to_measure(window, options)) {
        m.note = *why;
        return m;
    }
    const analysis::InRunSeries series = analysis::read_in_run_series(analysis_h5);
    const analysis::OrificeWindowMeans w = analysis::orifice_window(series, window.t_begin, window.t_end, blocks);
    m.snapshots = w.instants;
    if (w.mean.samples == 0) {
        m.note = w.instants == 0 ? "no analysis instant in the stationary window"
                                 : "no particle above the orifice at any instant of the window";
        return m;
    }
    m.measured = true;
    const std::pair<const char*, const analysis::WindowMean*> quantities[] = {
        {"phi", &w.phi}, {"phi_volume_mean", &w.phi_volume_mean}, {"v_z", &w.v_z}, {"p_k", &w.p_k},
        {"O_rr", &w.O_rr}, {"O_tt", &w.O_tt}, {"O_zz", &w.O_zz}, {"S", &w.S}};
    for (const auto& [name, q] : quantities)
        m.averages.push_back({name, q->mean, q->blocks >= 2 ? std::optional<double>(q->error) : std::nullopt});
    const analysis::AeffWindow a = analysis::aeff_window(series, window.t_begin, window.t_end, blocks);
    m.pairs = a.pairs;
    for (std::size_t b = 0; b < a.profile.z_over_d.size(); ++b) {
        if (a.profile.count[b] == 0) continue;
        m.aeff_profile.push_back({a.profile.z_over_d[b], a.profile.mean[b] / window.gravity,
                                  static_cast<int64_t>(a.profile.count[b])});
        m.aeff_error_over_g.push_back(a.block_error[b] / window.gravity);
    }
    if (w.mean.samples < w.instants)
        m.note = std::to_string(w.instants - w.mean.samples) + " of " + std::to_string(w.instants) +
                 " instants had no particle above the orifice";
    return m;
}

FieldFrames write_field_frames(const std::filesystem::path& run_h5, const std::filesystem::path& out_h5,
                               double silo_diameter, const FieldFramesOptions& options) {
    FieldFrames result;
    if (!options.enabled) {
        result.note = "field frames disabled (analysis.fields.enabled = false)";
        return result;
    }
    RunFileReader reader(run_h5.string());
    const ParticleAttributes particle = reader.particle();
    const std::vector<double> times = reader.snapshot_times();
    if (times.empty()) {
        result.note = "no snapshots (time.snapshot_interval = 0): no field frames";
        return result;
    }
    // Instants evenly spread over the run, each averaging its window; a run shorter than the
    // windows gets one frame over all of it.
    const double first = times.front(), last = times.back();
    const double h = std::min(options.half_width, 0.5 * (last - first));
    std::vector<double> centres;
    if (options.frames == 1 || last - first <= 2 * h) {
        centres.push_back(0.5 * (first + last));
    } else {
        for (int k = 0; k < options.frames; ++k)
            centres.push_back(first + h + k * (last - first - 2 * h) / (options.frames - 1));
    }
    double half = h > 0 ? h : 0.5 * options.half_width;
    if (!options.times.empty()) {
        // The instants asked for, each over its full window; those the run did not reach are left
        // out (a run that ended early has fewer frames).
        centres.clear();
        half = options.half_width;
        for (const double t : options.times)
            if (t - half < last && t + half > first) centres.push_back(t);
        if (centres.empty()) {
            result.note = "no snapshot near the instants of analysis.fields.times";
            return result;
        }
    }

    double top = 0.0;
    for (const Vec3& x : reader.snapshot(0).position) top = std::max(top, x.z);
    const analysis::CgOptions cg = analysis::column_cg_options(
        particle.equivalent_diameter, silo_diameter, top, particle.half_axis, particle.radius, options.nr, options.nz);
    analysis::CoarseGrainer grain(cg);
    std::vector<analysis::CgAverager> averages(centres.size(), analysis::CgAverager(cg));
    analysis::CgFields fields;
    for (std::size_t k = 0; k < times.size(); ++k) {
        std::vector<std::size_t> windows;
        for (std::size_t w = 0; w < centres.size(); ++w)
            if (analysis::in_field_window(times[k], centres[w], half, centres.size() == 1)) windows.push_back(w);
        if (windows.empty()) continue;
        grain(to_cg(reader.snapshot(static_cast<std::int64_t>(k)), particle), fields);
        for (std::size_t w : windows) averages[w].add(fields);
    }
    std::vector<analysis::CgFields> frames;
    for (std::size_t w = 0; w < centres.size(); ++w) {
        if (averages[w].count() == 0) continue;
        frames.push_back(averages[w].result());
        result.times.push_back(centres[w]);
    }
    if (frames.empty()) {
        result.note = "no snapshot in any frame window";
        return result;
    }
    analysis::write_cg_fields(out_h5, frames);
    result.written = true;
    return result;
}

}  // namespace silo::campaign
