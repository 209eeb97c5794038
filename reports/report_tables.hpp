// The report's tables, built from a campaign summary (tables.hpp renders them).
#pragma once

#include <vector>

#include "reports/claims.hpp"
#include "reports/summary.hpp"
#include "reports/tables.hpp"

namespace silo::reports {

// Tasks by state, per shape (discharges) and for the fills.
Table progress_table(const CampaignSummary& summary);
// Q for every (shape, D, f) the campaign plans, with the standard error over seeds and the
// number of seeds (finished, planned, without stationary flow).
Table flow_rate_table(const CampaignSummary& summary);
// Q_min / Q(0) and Q(f_top) / Q_min per (shape, D).
Table drop_rise_table(const CampaignSummary& summary);
// The same at whole numbers of D/d*, interpolated.
Table drop_rise_relative_table(const CampaignSummary& summary);
// Fits: the two power laws, the exponential (rods), Beverloo (spheres), Janda.
Table power_law_table(const CampaignSummary& summary);
Table exponential_table(const CampaignSummary& summary);
Table beverloo_table(const CampaignSummary& summary);
Table janda_table(const CampaignSummary& summary);
// Orifice averages per (shape, D, f), mean over seeds with standard errors.
Table orifice_table(const CampaignSummary& summary);
// The a_eff/g profiles per (shape, D, f) and bin, with their errors and samples.
Table aeff_table(const CampaignSummary& summary);
// Published claims beside the campaign's values.
Table claims_table(const std::vector<ClaimResult>& claims);
// Every measured point beside the simulated one at the same shape, D (within 0.5 mm) and f
// (within 0.005 Hz).
Table experiment_table(const CampaignSummary& summary);
// Points with fewer finished seeds than planned, and failed tasks with their errors.
Table missing_points_table(const CampaignSummary& summary);
Table failed_tasks_table(const CampaignSummary& summary);

}  // namespace silo::reports
