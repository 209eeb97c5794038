// Stand-in for orifice_measurement.cpp when silo_analysis is built without the coarse graining
// (campaign/CMakeLists.txt picks one of the two).
//
// TODO(orifice averages): this is where the orifice averages, the a_eff profile and the field
// frames of a discharge are computed; with analysis/orifice_averages.hpp in silo_analysis the real
// implementation is compiled instead and its results are stored with the flow rate.
#include "campaign/orifice_measurement.hpp"

namespace silo::campaign {

OrificeMeasurement measure_orifice(const std::filesystem::path&, const OrificeWindow&,
                                   const OrificeAnalysisOptions& options) {
    OrificeMeasurement m;
    m.note = options.enabled ? "orifice averages not computed: this build of silo has no coarse graining"
                             : "orifice analysis disabled (analysis.orifice.enabled = false)";
    return m;
}

FieldFrames write_field_frames(const std::filesystem::path&, const std::filesystem::path&, double,
                               const FieldFramesOptions& options) {
    FieldFrames f;
    f.note = options.enabled ? "field frames not written: this build of silo has no coarse graining"
                             : "field frames disabled (analysis.fields.enabled = false)";
    return f;
}

}  // namespace silo::campaign
