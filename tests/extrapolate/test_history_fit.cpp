// ΔV(t) / β(t) extrapolation against scipy.optimize.curve_fit, and its refusals.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <random>

#include "deflect/extrapolate/history_fit.hpp"

using namespace deflect::extrapolate;

namespace {
nlohmann::json load_cases() {
  const std::string path = std::string(DEFLECT_FIXTURE_DIR) + "/curve_fit_reference.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("missing fixture " + path + "; run /usr/bin/python3 scripts/gen_reference_fixtures.py");
  return nlohmann::json::parse(in).at("cases");
}
std::vector<double> doubles(const nlohmann::json& j) { return j.get<std::vector<double>>(); }
}  // namespace

TEST_CASE("fits match scipy.optimize.curve_fit", "[extrapolate][reference]") {
  for (const auto& c : load_cases()) {
    const std::string name = c.at("name");
    const Model model = c.at("model") == "exponential" ? Model::exponential : Model::exponential_gaussian;
    const auto t = doubles(c.at("t")), y = doubles(c.at("y"));
    const auto popt = doubles(c.at("scipy_popt")), perr = doubles(c.at("scipy_stderr"));
    const ModelFit fit = fit_model(model, t, y);  // automatic starts, unlike scipy's near-truth p0
    const Eigen::VectorXd stderr_ours = fit.standard_errors();
    const double c1_relative = std::abs(fit.parameters[0] - popt[0]) / std::abs(popt[0]);
    const double c1_in_stderr = std::abs(fit.parameters[0] - popt[0]) / stderr_ours[0];
    const double stderr_relative = std::abs(stderr_ours[0] - perr[0]) / perr[0];
    std::cout << name << ": C1 " << fit.parameters[0] << " vs scipy " << popt[0] << " (relative diff " << c1_relative
              << ", " << c1_in_stderr << " standard errors), stderr(C1) " << stderr_ours[0] << " vs " << perr[0]
              << " (relative diff " << stderr_relative << "), RSS " << fit.residual_sum_of_squares << " vs "
              << c.at("scipy_rss").get<double>() << "\n";
    INFO(name);
    CHECK(fit.converged);
    if (c.at("noise_sigma").get<double>() == 0.0) {
      CHECK(c1_relative < 1e-6);
    } else {
      CHECK(c1_in_stderr < 1.0);
      CHECK(stderr_relative < 1e-3);  // same optimum, same s²(JᵀJ)⁻¹
      for (std::size_t k = 0; k < popt.size(); ++k) CHECK(std::abs(fit.parameters[static_cast<Eigen::Index>(k)] - popt[k]) < stderr_ours[static_cast<Eigen::Index>(k)]);
    }
  }
}

TEST_CASE("model choice keeps the Gaussian bump only where the data show one", "[extrapolate]") {
  for (const auto& c : load_cases()) {
    const std::string name = c.at("name");
    if (c.at("noise_sigma").get<double>() == 0.0) continue;
    const HistoryFit fit = fit_history(doubles(c.at("t")), doubles(c.at("y")));
    const bool has_bump = c.at("model") == "exponential_gaussian";
    REQUIRE(fit.chosen);
    std::cout << name << ": chose " << model_name(fit.chosen->model) << " (BIC exp " << fit.exponential->bic
              << ", exp+gauss " << (fit.with_gaussian ? fit.with_gaussian->bic : NAN) << "; AICc "
              << fit.exponential->aicc << " / " << (fit.with_gaussian ? fit.with_gaussian->aicc : NAN) << "), dV_inf "
              << fit.asymptote << " +- " << fit.asymptote_stderr << ", truth C1 " << c.at("truth")[0]
              << ", trustworthy " << fit.trustworthy << "\n";
    INFO(name);
    CHECK((fit.chosen->model == Model::exponential_gaussian) == has_bump);
    const double truth_c1 = c.at("truth")[0].get<double>();
    CHECK(std::abs(fit.asymptote - truth_c1) < 4.0 * fit.asymptote_stderr);
    CHECK(fit.trustworthy);
    const double t_end = doubles(c.at("t")).back();
    CHECK(fit.predict(t_end) == Approx(evaluate(fit.chosen->model, fit.chosen->parameters, t_end)));
    CHECK(fit.predict(1e6) == Approx(fit.asymptote).epsilon(1e-9));
  }
}

TEST_CASE("untrustworthy histories are flagged, not dressed up", "[extrapolate]") {
  const Eigen::Vector3d truth(-0.0197, 2.0, 0.0);
  const auto curve = [&](double t) { return evaluate(Model::exponential, truth, t); };
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 1e-4);

  SECTION("too few points") {
    const std::vector<double> t{0.1, 0.2, 0.3}, y{curve(0.1), curve(0.2), curve(0.3)};
    const HistoryFit fit = fit_history(t, y);
    CHECK_FALSE(fit.trustworthy);
    CHECK(std::isnan(fit.asymptote));
    REQUIRE(!fit.problems.empty());
    CHECK_THAT(fit.problems.front(), Catch::Contains("too few points"));
  }
  SECTION("history far shorter than the rise time") {
    std::vector<double> t, y;
    for (int i = 1; i <= 30; ++i) {
      t.push_back(0.005 * i);  // t_max = 0.15 s, C2·t_max = 0.3
      y.push_back(curve(t.back()) + noise(rng));
    }
    const HistoryFit fit = fit_history(t, y);
    std::cout << "short history: dV_inf " << fit.asymptote << " +- " << fit.asymptote_stderr << ", problems:";
    for (const auto& p : fit.problems) std::cout << " [" << p << "]";
    std::cout << "\n";
    CHECK_FALSE(fit.trustworthy);
  }
  SECTION("flat history") {
    const std::vector<double> t{0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, y(6, -0.01);
    const HistoryFit fit = fit_history(t, y);
    CHECK_FALSE(fit.trustworthy);
    CHECK_THAT(fit.problems.front(), Catch::Contains("flat"));
  }
  SECTION("a clean, long history is trusted and recovers C1") {
    std::vector<double> t, y;
    for (int i = 1; i <= 60; ++i) {
      t.push_back(0.05 * i);
      y.push_back(curve(t.back()) + noise(rng));
    }
    const HistoryFit fit = fit_history(t, y);
    const double error = std::abs(fit.asymptote - truth[0]);
    std::cout << "clean history: |dV_inf - truth| " << error << " (stderr " << fit.asymptote_stderr << ")\n";
    CHECK(fit.trustworthy);
    CHECK(error < 4.0 * fit.asymptote_stderr);
  }
}

TEST_CASE("history fit rejects malformed input with a message", "[extrapolate][errors]") {
  const std::vector<double> t{0.1, 0.2, 0.3, 0.4}, y{1, 2, 3, 4};
  CHECK_THROWS_WITH(fit_history(t, std::vector<double>{1, 2, 3}), Catch::Contains("4 times but 3 values"));
  CHECK_THROWS_WITH(fit_history(std::vector<double>{}, std::vector<double>{}), Catch::Contains("empty"));
  CHECK_THROWS_WITH(fit_history(std::vector<double>{0.1, 0.3, 0.2, 0.4}, y), Catch::Contains("increase strictly"));
  CHECK_THROWS_WITH(fit_history(t, std::vector<double>{1, NAN, 3, 4}), Catch::Contains("sample 1 is not finite"));
  CHECK_THROWS_WITH(fit_model(Model::exponential_gaussian, t, y), Catch::Contains("needs at least 7 points"));
}

TEST_CASE("fit summary serialises with its verdict", "[extrapolate][json]") {
  std::vector<double> t, y;
  for (int i = 1; i <= 40; ++i) {
    t.push_back(0.05 * i);
    y.push_back(-0.02 * (1.0 - std::exp(-2.0 * t.back())));
  }
  const nlohmann::json j = to_json(fit_history(t, y));
  std::cout << "fit JSON: " << j.dump() << "\n";
  CHECK(j.at("dv_inf").get<double>() == Approx(-0.02).epsilon(1e-9));
  CHECK(j.at("trustworthy").get<bool>());
  CHECK(j.at("chosen").at("model") == "exponential");
  const nlohmann::json none = to_json(fit_history(std::vector<double>{0.1, 0.2}, std::vector<double>{1.0, 2.0}));
  CHECK(none.at("dv_inf").is_null());
  CHECK_FALSE(none.at("trustworthy").get<bool>());
}
