#include "reports/fits.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <unsupported/Eigen/NonLinearOptimization>

#include "analysis/sample_statistics.hpp"

namespace silo::reports {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The weighted residuals (model - y) / sigma and their Jacobian, in the form Eigen's
// LevenbergMarquardt expects of a functor.
struct WeightedResiduals {
    using Scalar = double;
    using InputType = Eigen::VectorXd;
    using ValueType = Eigen::VectorXd;
    using JacobianType = Eigen::MatrixXd;
    enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

    const DataSeries& data;
    const FitModel& model;
    std::vector<double> weight;
    int parameters;

    int inputs() const { return parameters; }
    int values() const { return static_cast<int>(data.x.size()); }

    int operator()(const Eigen::VectorXd& params, Eigen::VectorXd& residual) const {
        Eigen::VectorXd gradient(parameters);
        for (int i = 0; i < values(); ++i) {
            residual[i] = (model(params, data.x[i], gradient) - data.y[i]) * weight[i];
            if (!std::isfinite(residual[i])) return -1;  // stops the solver: reported as failure
        }
        return 0;
    }
    int df(const Eigen::VectorXd& params, Eigen::MatrixXd& jacobian) const {
        Eigen::VectorXd gradient(parameters);
        for (int i = 0; i < values(); ++i) {
            model(params, data.x[i], gradient);
            jacobian.row(i) = gradient.transpose() * weight[i];
        }
        return jacobian.allFinite() ? 0 : -1;
    }
};

bool all_positive(const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double s) { return s > 0 && std::isfinite(s); });
}

// The straight line through the points that starts a fit, {a, b} of y = a + b x: the
// least-squares line, flat at the mean where all x are equal.
std::pair<double, double> straight_line(const std::vector<double>& x, const std::vector<double>& y) {
    const analysis::StraightLine line = analysis::least_squares_line(x, y);
    return {line.intercept, line.determined ? line.slope : 0.0};
}

FitResult failure(const std::string& model, const DataSeries& data, const std::string& why) {
    FitResult r;
    r.model = model;
    r.points = static_cast<int>(data.x.size());
    r.message = why;
    if (!data.x.empty()) {
        r.x_min = *std::min_element(data.x.begin(), data.x.end());
        r.x_max = *std::max_element(data.x.begin(), data.x.end());
    }
    return r;
}

bool positive_values(const DataSeries& data) { return all_positive(data.y); }

}  // namespace

const FitParameter* FitResult::parameter(const std::string& name) const {
    for (const FitParameter& p : parameters)
        if (p.name == name) return &p;
    return nullptr;
}

FitResult fit_least_squares(const std::string& model_name, const DataSeries& data, const FitModel& model,
                            Eigen::VectorXd start, const std::vector<std::string>& names) {
    const int n = static_cast<int>(data.x.size());
    const int p = static_cast<int>(start.size());
    FitResult result = failure(model_name, data, "");
    if (n <= p) {
        result.message = "needs more than " + std::to_string(p) + " points, has " + std::to_string(n);
        return result;
    }
    result.weighted = data.sigma.size() == data.x.size() && all_positive(data.sigma);
    WeightedResiduals residuals{data, model, std::vector<double>(n, 1.0), p};
    if (result.weighted)
        for (int i = 0; i < n; ++i) residuals.weight[i] = 1.0 / data.sigma[i];

    Eigen::LevenbergMarquardt<WeightedResiduals> solver(residuals);
    solver.parameters.maxfev = 4000;
    Eigen::VectorXd x = start;
    const auto status = solver.minimize(x);
    using namespace Eigen::LevenbergMarquardtSpace;
    // 6-8: the tolerances cannot be met any better, which happens at a solution too.
    const bool converged = status == RelativeReductionTooSmall || status == RelativeErrorTooSmall ||
                           status == RelativeErrorAndReductionTooSmall || status == CosinusTooSmall ||
                           status == FtolTooSmall || status == XtolTooSmall || status == GtolTooSmall;
    if (!converged || !x.allFinite()) {
        result.message = "Levenberg-Marquardt did not converge (status " + std::to_string(static_cast<int>(status)) + ")";
        return result;
    }

    Eigen::VectorXd r(n);
    residuals(x, r);
    Eigen::MatrixXd J(n, p);
    residuals.df(x, J);
    const double chi2 = r.squaredNorm();
    result.chi2_reduced = chi2 / (n - p);
    double relative = 0.0;
    Eigen::VectorXd gradient(p);
    for (int i = 0; i < n; ++i) {
        const double e = (model(x, data.x[i], gradient) - data.y[i]) / data.y[i];
        relative += e * e;
    }
    result.rms_relative_residual = std::sqrt(relative / n);

    // Covariance with the columns scaled to unit norm first, so that parameters of very
    // different magnitude (an amplitude of 1e-4 beside an exponent of 2.5) do not make a
    // well-determined problem look singular.
    Eigen::VectorXd scale = J.colwise().norm().transpose();
    bool determined = (scale.array() > 0).all();
    Eigen::MatrixXd covariance = Eigen::MatrixXd::Constant(p, p, kNaN);
    if (determined) {
        const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(Js.transpose() * Js);
        const Eigen::VectorXd lambda = eigen.eigenvalues();
        determined = lambda.minCoeff() > 1e-12 * lambda.maxCoeff();
        if (determined) {
            const Eigen::MatrixXd inverse =
                eigen.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
            covariance = scale.cwiseInverse().asDiagonal() * inverse * scale.cwiseInverse().asDiagonal() *
                         result.chi2_reduced;
        }
    }
    for (int k = 0; k < p; ++k)
        result.parameters.push_back({names[k], x[k], determined ? std::sqrt(covariance(k, k)) : kNaN});
    result.ok = true;
    if (!determined) result.message = "parameters not separately determined by the data (singular J^T J)";
    return result;
}

FitResult fit_power_law(const DataSeries& data) {
    const std::string name = "power law";
    if (data.x.size() < 3) return failure(name, data, "needs at least 3 points");
    if (!positive_values(data) || !all_positive(data.x)) return failure(name, data, "needs x > 0 and y > 0");
    std::vector<double> lx, ly;
    for (std::size_t i = 0; i < data.x.size(); ++i) {
        lx.push_back(std::log(data.x[i]));
        ly.push_back(std::log(data.y[i]));
    }
    const auto [a, b] = straight_line(lx, ly);
    const FitModel model = [](const Eigen::VectorXd& params, double x, Eigen::Ref<Eigen::VectorXd> gradient) {
        const double v = std::pow(x, params[1]);
        gradient[0] = v;
        gradient[1] = params[0] * v * std::log(x);
        return params[0] * v;
    };
    return fit_least_squares(name, data, model, Eigen::Vector2d(std::exp(a), b), {"A", "n"});
}

FitResult fit_exponential(const DataSeries& data) {
    const std::string name = "exponential";
    if (data.x.size() < 3) return failure(name, data, "needs at least 3 points");
    if (!positive_values(data)) return failure(name, data, "needs y > 0");
    std::vector<double> ly;
    for (double y : data.y) ly.push_back(std::log(y));
    const auto [a, b] = straight_line(data.x, ly);
    const FitModel model = [](const Eigen::VectorXd& params, double x, Eigen::Ref<Eigen::VectorXd> gradient) {
        const double e = std::exp(params[1] * x);
        gradient[0] = e;
        gradient[1] = params[0] * x * e;
        return params[0] * e;
    };
    return fit_least_squares(name, data, model, Eigen::Vector2d(std::exp(a), b), {"A", "kappa"});
}

FitResult fit_beverloo(const DataSeries& data, double d, double rho_b, double g) {
    const std::string name = "Beverloo";
    if (data.x.size() < 3) return failure(name, data, "needs at least 3 points");
    if (!positive_values(data) || !(d > 0)) return failure(name, data, "needs Q > 0 and d > 0");
    const double prefactor = rho_b * std::sqrt(g);
    const double x_min = *std::min_element(data.x.begin(), data.x.end());
    // Start: k on a grid below D_min / d, C by linear least squares for each; the best pair.
    double best_k = 0, best_c = 0, best_sse = std::numeric_limits<double>::infinity();
    for (int step = 0; step < 60; ++step) {
        const double k = 0.97 * x_min / d * step / 60.0;
        double num = 0, den = 0;
        for (std::size_t i = 0; i < data.x.size(); ++i) {
            const double u = prefactor * std::pow(data.x[i] - k * d, 2.5);
            num += u * data.y[i];
            den += u * u;
        }
        const double c = num / den;
        double sse = 0;
        for (std::size_t i = 0; i < data.x.size(); ++i) {
            const double e = (c * prefactor * std::pow(data.x[i] - k * d, 2.5) - data.y[i]) / data.y[i];
            sse += e * e;
        }
        if (sse < best_sse) best_sse = sse, best_k = k, best_c = c;
    }
    const FitModel model = [d, prefactor](const Eigen::VectorXd& params, double x, Eigen::Ref<Eigen::VectorXd> grad) {
        // Below k d the law has no flow; the clamp keeps the solver finite if a step goes there.
        const double u = std::max(x - params[1] * d, 1e-12);
        grad[0] = prefactor * std::pow(u, 2.5);
        grad[1] = -2.5 * d * params[0] * prefactor * std::pow(u, 1.5);
        return params[0] * prefactor * std::pow(u, 2.5);
    };
    return fit_least_squares(name, data, model, Eigen::Vector2d(best_c, best_k), {"C", "k"});
}

FitResult fit_janda(const DataSeries& data, double d) {
    const std::string name = "Janda";
    if (data.x.size() < 4) return failure(name, data, "needs at least 4 points");
    if (!positive_values(data) || !(d > 0)) return failure(name, data, "needs Q > 0 and d > 0");
    // Start: for alpha_2 on a grid the model is linear in (C', C' alpha_1); the best triple.
    Eigen::Vector3d start(0, 0.5, 6.0);
    double best = std::numeric_limits<double>::infinity();
    for (int step = 1; step <= 80; ++step) {
        const double alpha2 = 0.25 * step;
        Eigen::MatrixXd A(data.x.size(), 2);
        Eigen::VectorXd b(data.x.size());
        for (std::size_t i = 0; i < data.x.size(); ++i) {
            const double p = std::pow(data.x[i], 2.5);
            A(i, 0) = p / data.y[i];
            A(i, 1) = -std::exp(-data.x[i] / (alpha2 * d)) * p / data.y[i];
            b[i] = 1.0;
        }
        const Eigen::Vector2d s = A.colPivHouseholderQr().solve(b);
        const double sse = (A * s - b).squaredNorm();
        if (s[0] > 0 && sse < best) best = sse, start = {s[0], s[1] / s[0], alpha2};
    }
    const FitModel model = [d](const Eigen::VectorXd& params, double x, Eigen::Ref<Eigen::VectorXd> grad) {
        const double power = std::pow(x, 2.5);
        const double e = std::exp(-x / (params[2] * d));
        grad[0] = (1 - params[1] * e) * power;
        grad[1] = -params[0] * e * power;
        grad[2] = -params[0] * params[1] * power * e * x / (params[2] * params[2] * d);
        return params[0] * (1 - params[1] * e) * power;
    };
    FitResult r = fit_least_squares(name, data, model, start, {"C'", "alpha_1", "alpha_2"});
    if (r.ok) {
        const double a1 = r.parameters[1].value, a2 = r.parameters[2].value;
        if (!(a1 > 0 && a1 <= 1 && a2 > 0)) {
            r.ok = false;
            r.message = "does not apply: alpha_1 = " + std::to_string(a1) + ", alpha_2 = " + std::to_string(a2) +
                        " outside 0 < alpha_1 <= 1, alpha_2 > 0";
        }
    }
    return r;
}

double evaluate_power_law(const FitResult& fit, double x) {
    if (!fit.ok) return kNaN;
    return fit.parameters[0].value * std::pow(x, fit.parameters[1].value);
}

double evaluate_exponential(const FitResult& fit, double x) {
    if (!fit.ok) return kNaN;
    return fit.parameters[0].value * std::exp(fit.parameters[1].value * x);
}

double evaluate_beverloo(const FitResult& fit, double x, double d, double rho_b, double g) {
    if (!fit.ok) return kNaN;
    const double u = x - fit.parameters[1].value * d;
    return u > 0 ? fit.parameters[0].value * rho_b * std::sqrt(g) * std::pow(u, 2.5) : 0.0;
}

}  // namespace silo::reports
