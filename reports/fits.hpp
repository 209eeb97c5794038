// Least-squares fits of Q(D) with parameter uncertainties: Eigen's Levenberg-Marquardt
// (unsupported/Eigen/NonLinearOptimization, a port of MINPACK's lmder) with analytic Jacobians.
//
// Uncertainties: covariance = (J^T J)^-1 s^2 at the solution, J the Jacobian of the weighted
// residuals (y_i - model_i) / sigma_i and s^2 = chi^2 / (n - p). Scaling by s^2 makes the
// errors reflect the scatter actually seen about the curve, so they stay meaningful when the
// seed errors are rough (three seeds) or absent (then every sigma_i = 1).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace silo::reports {

struct DataSeries {
    std::vector<double> x, y;
    std::vector<double> sigma;  // empty, or one per point; used as weights only if all > 0
};

struct FitParameter {
    std::string name;
    double value = 0.0;
    double error = 0.0;  // one standard deviation; NaN when not determined
};

struct FitResult {
    std::string model;
    bool ok = false;
    std::string message;  // why not ok, or a caveat
    std::vector<FitParameter> parameters;
    int points = 0;
    double chi2_reduced = 0.0;           // chi^2 / (n - p) with the weights used
    double rms_relative_residual = 0.0;  // sqrt(mean((y - model)^2 / y^2))
    double x_min = 0.0, x_max = 0.0;
    bool weighted = false;

    const FitParameter* parameter(const std::string& name) const;
};

// model(p, x, gradient): the value at x; writes d model / d p into gradient (size p).
using FitModel = std::function<double(const Eigen::VectorXd& p, double x, Eigen::Ref<Eigen::VectorXd> gradient)>;

// The general fit. ok: converged, finite parameters, and n > p; errors need n > p.
FitResult fit_least_squares(const std::string& model_name, const DataSeries& data, const FitModel& model,
                            Eigen::VectorXd start, const std::vector<std::string>& names);

// y = A x^n (x > 0, y > 0). Start: straight line through log y against log x.
FitResult fit_power_law(const DataSeries& data);

// y = A exp(kappa x) (y > 0). Start: straight line through log y against x.
FitResult fit_exponential(const DataSeries& data);

// Beverloo: Q = C rho_b sqrt(g) (D - k d)^(5/2), D and d in m, Q in kg/s; fits C and k.
FitResult fit_beverloo(const DataSeries& data, double particle_diameter_m, double bulk_density,
                       double gravity = 9.8);

// Janda et al. (PRL 2012): Q = C' (1 - alpha_1 exp(-D / (alpha_2 d))) D^(5/2); fits C',
// alpha_1 (dimensionless) and alpha_2 (in particle diameters d).
FitResult fit_janda(const DataSeries& data, double particle_diameter);

// The model evaluated with a fit's parameters, for drawing the curve (NaN if not ok).
double evaluate_power_law(const FitResult& fit, double x);
double evaluate_exponential(const FitResult& fit, double x);
double evaluate_beverloo(const FitResult& fit, double x, double particle_diameter_m, double bulk_density,
                         double gravity = 9.8);

}  // namespace silo::reports
