// deflect analyze trends: the bootstrap slope against least-squares theory.
#include "deflect/campaign/analyze.hpp"

#include "test_query_support.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <random>
#include <sstream>

using namespace deflect;

namespace {

struct Sample {
  std::vector<double> x, y;
  double sxx = 0.0;
  double residual_sd = 0.0;  // of the OLS fit
};

Sample line_with_noise(std::size_t n, double slope, double noise_sd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, 10.0);
  std::normal_distribution<double> noise(0.0, noise_sd);
  Sample s;
  for (std::size_t i = 0; i < n; ++i) {
    s.x.push_back(ux(rng));
    s.y.push_back(2.0 + slope * s.x.back() + noise(rng));
  }
  double mx = 0.0;
  for (double v : s.x) mx += v / static_cast<double>(n);
  for (double v : s.x) s.sxx += (v - mx) * (v - mx);
  return s;
}

}  // namespace

TEST_CASE("analyze: bootstrap slope sd matches the least-squares standard error", "[analyze]") {
  // Homoscedastic noise: the pair bootstrap's sd of the slope converges to σ / sqrt(Sxx).
  const double sigma = 0.5, slope = 3.0;
  const auto s = line_with_noise(200, slope, sigma, 7);
  const auto fit = campaign::bootstrap_slope(s.x, s.y, {}, 10'000, 11);
  const double theory_se = sigma / std::sqrt(s.sxx);
  // The textbook standard error from this sample's residuals, s / sqrt(Sxx), s² = RSS / (n − 2):
  // what the bootstrap estimates (σ itself is unknown to it).
  double rss = 0.0;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const double r = s.y[i] - (fit.intercept + fit.slope * s.x[i]);
    rss += r * r;
  }
  const double sample_se = std::sqrt(rss / static_cast<double>(s.x.size() - 2)) / std::sqrt(s.sxx);
  const double rel = std::abs(fit.sd - sample_se) / sample_se;
  std::cout << "bootstrap slope " << fit.mean << " +- " << fit.sd << " (OLS " << fit.slope << ", residual se "
            << sample_se << ", sigma/sqrt(Sxx) " << theory_se << ", rel. diff of sd " << rel << ")\n";
  CHECK(fit.resamples_used == 10'000);
  CHECK(rel < 0.1);
  CHECK(std::abs(fit.mean - slope) < 4.0 * theory_se);
  CHECK(std::abs(fit.mean - fit.slope) < 0.2 * theory_se);  // the bootstrap is centred on OLS
  CHECK(fit.significant());

  // No trend at all: the 95 % interval contains zero.
  const auto flat = line_with_noise(200, 0.0, sigma, 8);
  const auto none = campaign::bootstrap_slope(flat.x, flat.y, {}, 10'000, 12);
  std::cout << "flat: slope " << none.mean << " +- " << none.sd << ", 95% [" << none.low << ", " << none.high << "]\n";
  CHECK_FALSE(none.significant());
}

TEST_CASE("analyze: standard errors of the outputs widen the slope as propagation says", "[analyze]") {
  // Points exactly on a line, each y uncertain by s: resampling pairs alone gives no spread; the
  // perturbation gives sd(slope) = s / sqrt(Sxx) (to the spread of Sxx over resamples).
  const auto s = line_with_noise(400, -1.5, 0.0, 9);
  const double y_sd = 0.2;
  const std::vector<double> sd(s.x.size(), y_sd);
  const auto exact = campaign::bootstrap_slope(s.x, s.y, {}, 2'000, 13);
  CHECK(exact.sd < 1e-12);
  const auto fit = campaign::bootstrap_slope(s.x, s.y, sd, 10'000, 13);
  const double theory = y_sd / std::sqrt(s.sxx);
  const double rel = std::abs(fit.sd - theory) / theory;
  std::cout << "perturbed: slope sd " << fit.sd << " vs propagated " << theory << " (rel. diff " << rel << ")\n";
  CHECK(rel < 0.1);
  CHECK_THROWS_AS(campaign::bootstrap_slope(std::vector<double>{1, 1, 1}, std::vector<double>{1, 2, 3}, {}, 10, 1),
                  std::invalid_argument);
  CHECK_THROWS_AS(campaign::bootstrap_slope(std::vector<double>{1, 2}, std::vector<double>{1, 2}, {}, 10, 1),
                  std::invalid_argument);
}

TEST_CASE("analyze: trends of a campaign use log10 for its log axes", "[analyze]") {
  auto store = db::Store::open_memory();
  const auto id = store.create_campaign(campaign::test::query_test_campaign());
  // ΔV∞ = −0.02 − 0.002 log10(Y_s0 / 1 Pa) exactly; β∞ = 2 + 100 φ (the support's rule).
  std::vector<campaign::test::RunOutputs> runs;
  for (int k = 0; k < 12; ++k) {
    const double y = std::pow(10.0, 3.0 + 0.4 * k);
    runs.push_back({y, 1e9 * (1 + k % 3), 0.1 + 0.03 * k, db::RunState::finished, -0.02 - 0.002 * std::log10(y), 5e8,
                    10, 0.1, 30});
  }
  campaign::test::add_query_runs(store, id, 0, runs);
  const auto rows = campaign::load_rows(store, store.only_campaign());
  campaign::TrendOptions options;
  options.resamples = 2'000;
  const auto trends = campaign::fit_trends(rows, store.only_campaign(), store.phases(id), options);
  REQUIRE(trends.size() == 6);
  const auto& dv_y = trends[0];
  CHECK(dv_y.input == "Y_s0_Pa");
  CHECK(dv_y.log10_input);
  REQUIRE(dv_y.fit);
  std::cout << "trend dV_inf vs log10(Y_s0): " << dv_y.fit->mean << " (exact -0.002), sd " << dv_y.fit->sd << "\n";
  // The stored stderr (1e-5 m/s per run) perturbs ΔV∞ a little; the slope stays near −0.002.
  CHECK(std::abs(dv_y.fit->slope + 0.002) < 1e-12);
  CHECK(std::abs(dv_y.fit->mean + 0.002) < 5e-5);
  CHECK(dv_y.fit->significant());
  const auto& beta_phi = trends[5];
  CHECK(beta_phi.input == "porosity");
  CHECK_FALSE(beta_phi.log10_input);
  REQUIRE(beta_phi.fit);
  CHECK(std::abs(beta_phi.fit->slope - 100.0) < 1e-9);
  std::ostringstream text, json;
  campaign::write_trends(text, trends, rows.size(), campaign::OutputFormat::table);
  campaign::write_trends(json, trends, rows.size(), campaign::OutputFormat::json);
  CHECK(text.str().find("log10(Y_s0_Pa)") != std::string::npos);
  CHECK(nlohmann::json::parse(json.str()).at("trends").size() == 6);
}
