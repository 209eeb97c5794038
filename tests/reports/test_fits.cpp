// The report's fits recover known parameters from synthetic noisy data, and their reported
// errors are honest: over many noise realisations the fitted values scatter as the errors say.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "reports/fits.hpp"

namespace silo::reports {
namespace {

struct Truth {
    std::vector<double> parameters;
};

// Data y = model(x) (1 + relative_noise * N(0,1)), with sigma = relative_noise * model(x).
DataSeries noisy(const std::vector<double>& x, const std::function<double(double)>& model, double relative_noise,
                 std::mt19937& rng) {
    std::normal_distribution<double> gauss(0.0, 1.0);
    DataSeries d;
    for (double xi : x) {
        const double y = model(xi);
        d.x.push_back(xi);
        d.y.push_back(y * (1 + relative_noise * gauss(rng)));
        d.sigma.push_back(relative_noise * y);
    }
    return d;
}

std::vector<double> grid(double lo, double hi, int n) {
    std::vector<double> x;
    for (int i = 0; i < n; ++i) x.push_back(lo + (hi - lo) * i / (n - 1));
    return x;
}

// Over `trials` realisations: the errors are scaled by s^2 estimated from the n - p residual
// degrees of freedom, so (value - truth) / error follows Student's t with n - p (4 to 6 here)
// degrees of freedom: within one error in 63-64 % of the trials, beyond five in 0.3-0.8 %.
// Checked: within one error in 55-75 % of the trials, beyond five in at most 2 %, the mean
// reported error equal to the actual scatter of the estimates within 25 %, and no bias beyond
// three standard errors of the mean.
void check_calibration(const std::function<FitResult(std::mt19937&)>& fit_once, const std::vector<double>& truth,
                       int trials = 400) {
    std::mt19937 rng(12345);
    const std::size_t p = truth.size();
    std::vector<int> within_one(p, 0), beyond_five(p, 0);
    std::vector<double> sum(p, 0), sum2(p, 0), error_sum(p, 0);
    for (int t = 0; t < trials; ++t) {
        const FitResult r = fit_once(rng);
        ASSERT_TRUE(r.ok) << r.message;
        ASSERT_EQ(r.parameters.size(), p);
        for (std::size_t k = 0; k < p; ++k) {
            const double v = r.parameters[k].value, e = r.parameters[k].error;
            ASSERT_TRUE(std::isfinite(e) && e > 0) << r.parameters[k].name;
            within_one[k] += std::abs(v - truth[k]) <= e;
            beyond_five[k] += std::abs(v - truth[k]) > 5 * e;
            sum[k] += v;
            sum2[k] += v * v;
            error_sum[k] += e;
        }
    }
    for (std::size_t k = 0; k < p; ++k) {
        const double fraction = static_cast<double>(within_one[k]) / trials;
        EXPECT_GT(fraction, 0.55) << "parameter " << k;
        EXPECT_LT(fraction, 0.75) << "parameter " << k;
        EXPECT_LE(beyond_five[k], trials / 50) << "parameter " << k;
        const double mean = sum[k] / trials, scatter = std::sqrt(sum2[k] / trials - mean * mean);
        const double reported = error_sum[k] / trials;
        std::printf("  parameter %zu: within 1 error %.0f %%, beyond 5 errors %d of %d, reported error / scatter %.2f\n", k,
                    100 * fraction, beyond_five[k], trials, reported / scatter);
        EXPECT_NEAR(reported / scatter, 1.0, 0.25) << "parameter " << k << ": reported " << reported << ", scatter " << scatter;
        EXPECT_NEAR(mean, truth[k], 3 * scatter / std::sqrt(trials)) << "parameter " << k << " is biased";
    }
}

TEST(Fits, PowerLawRecoversAmplitudeAndExponent) {
    const double A = 2e-3, n = 2.5;
    const auto x = grid(30, 90, 8);
    check_calibration([&](std::mt19937& rng) { return fit_power_law(noisy(x, [&](double d) { return A * std::pow(d, n); }, 0.03, rng)); },
                      {A, n});
}

TEST(Fits, ExponentialRecoversKappa) {
    const double A = 1.5, kappa = 0.084;
    const auto x = grid(25, 60, 6);
    check_calibration([&](std::mt19937& rng) { return fit_exponential(noisy(x, [&](double d) { return A * std::exp(kappa * d); }, 0.04, rng)); },
                      {A, kappa});
}

TEST(Fits, BeverlooRecoversCAndK) {
    const double C = 0.58, k = 1.5, d = 9.9e-3, rho_b = 0.6 * 620;
    const auto x = grid(0.030, 0.090, 8);
    check_calibration(
        [&](std::mt19937& rng) {
            return fit_beverloo(noisy(x, [&](double D) { return C * rho_b * std::sqrt(9.8) * std::pow(D - k * d, 2.5); }, 0.02, rng),
                                d, rho_b);
        },
        {C, k});
}

TEST(Fits, JandaRecoversItsParametersWithinErrors) {
    // Three correlated parameters from 10 points: checked for one realisation, within 3 errors.
    const double C = 2e-3, a1 = 0.5, a2 = 6.0, d = 9.9;
    std::mt19937 rng(99);
    const auto x = grid(20, 110, 10);
    const FitResult r =
        fit_janda(noisy(x, [&](double D) { return C * (1 - a1 * std::exp(-D / (a2 * d))) * std::pow(D, 2.5); }, 0.01, rng), d);
    ASSERT_TRUE(r.ok) << r.message;
    const double truth[] = {C, a1, a2};
    for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(std::isfinite(r.parameters[k].error));
        EXPECT_LT(std::abs(r.parameters[k].value - truth[k]), 3 * r.parameters[k].error) << r.parameters[k].name;
    }
}

TEST(Fits, UnweightedFitTakesErrorsFromTheScatter) {
    // No sigma given: every point weighs the same, which is right for noise of constant size.
    const double A = 2e-3, n = 2.5;
    const auto x = grid(30, 90, 8);
    check_calibration(
        [&](std::mt19937& rng) {
            std::normal_distribution<double> gauss(0.0, 1.0);
            DataSeries d;
            for (double xi : x) d.x.push_back(xi), d.y.push_back(A * std::pow(xi, n) + 3.0 * gauss(rng));
            FitResult r = fit_power_law(d);
            EXPECT_FALSE(r.weighted);
            return r;
        },
        {A, n});
}

TEST(Fits, ExactDataGivesTheParametersAndTinyErrors) {
    DataSeries d;
    for (double x : grid(30, 90, 6)) d.x.push_back(x), d.y.push_back(3.0 * std::exp(0.1 * x));
    const FitResult r = fit_exponential(d);
    ASSERT_TRUE(r.ok);
    EXPECT_NEAR(r.parameters[1].value, 0.1, 1e-8);
    EXPECT_NEAR(r.parameters[0].value, 3.0, 1e-6);
    EXPECT_LT(r.parameters[1].error, 1e-6);
    EXPECT_LT(r.rms_relative_residual, 1e-8);
}

TEST(Fits, TooFewPointsOrBadValuesAreReportedNotThrown) {
    DataSeries two{{30, 40}, {1, 2}, {}};
    EXPECT_FALSE(fit_power_law(two).ok);
    EXPECT_FALSE(fit_exponential(two).ok);
    EXPECT_FALSE(fit_beverloo(two, 0.01, 372).ok);
    EXPECT_FALSE(fit_janda(DataSeries{{30, 40, 50}, {1, 2, 3}, {}}, 10).ok);
    const FitResult negative = fit_power_law(DataSeries{{30, 40, 50}, {1, -2, 3}, {}});
    EXPECT_FALSE(negative.ok);
    EXPECT_FALSE(negative.message.empty());
    // Exactly as many points as parameters: no error estimate is possible, and none is invented.
    const FitResult exact = fit_least_squares(
        "line", DataSeries{{1, 2}, {1, 2}, {}},
        [](const Eigen::VectorXd& p, double x, Eigen::Ref<Eigen::VectorXd> g) {
            g[0] = 1;
            g[1] = x;
            return p[0] + p[1] * x;
        },
        Eigen::Vector2d(0, 0), {"a", "b"});
    EXPECT_FALSE(exact.ok);
}

TEST(Fits, JandaOutsideItsRangeSaysItDoesNotApply) {
    // A pure power law with a rising prefactor: alpha_1 comes out negative.
    DataSeries d;
    for (double x : grid(20, 100, 8)) d.x.push_back(x), d.y.push_back(1e-3 * (1 + 0.5 * std::exp(-x / 30)) * std::pow(x, 2.5));
    const FitResult r = fit_janda(d, 10);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.message.find("does not apply"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace silo::reports
