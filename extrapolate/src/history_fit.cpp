#include "deflect/extrapolate/history_fit.hpp"

#include <nlohmann/json.hpp>
#include <unsupported/Eigen/NonLinearOptimization>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace deflect::extrapolate {
namespace detail {

constexpr double infinity = std::numeric_limits<double>::infinity();
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();
// exp() arguments are clamped here so a wild trial step of the optimiser yields a large but
// finite residual (which LM rejects) rather than inf/NaN (which would end the minimisation).
constexpr double max_exponent = 600.0;

// The history on rescaled axes: tau = t / time_scale, v = y / value_scale, both O(1).
struct ScaledHistory {
  Eigen::VectorXd tau, v;
  double time_scale = 1.0, value_scale = 1.0;
};

ScaledHistory rescale(std::span<const double> times, std::span<const double> values) {
  ScaledHistory h;
  const auto n = static_cast<Eigen::Index>(times.size());
  h.tau.resize(n);
  h.v.resize(n);
  h.time_scale = std::max(std::abs(times.front()), std::abs(times.back()));
  if (h.time_scale == 0.0) h.time_scale = 1.0;
  h.value_scale = 0.0;
  for (const double y : values) h.value_scale = std::max(h.value_scale, std::abs(y));
  if (h.value_scale == 0.0) h.value_scale = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    h.tau[i] = times[static_cast<std::size_t>(i)] / h.time_scale;
    h.v[i] = values[static_cast<std::size_t>(i)] / h.value_scale;
  }
  return h;
}

// Natural C = D · c for scaled parameters c.
Eigen::VectorXd unit_factors(Model model, const ScaledHistory& h) {
  Eigen::VectorXd d(static_cast<Eigen::Index>(parameter_count(model)));
  d.head<3>() << h.value_scale, 1.0 / h.time_scale, h.time_scale;
  if (model == Model::exponential_gaussian) d.tail<3>() << h.value_scale, h.time_scale, h.time_scale * h.time_scale;
  return d;
}

// Optimiser variables: c with C2 and C6 replaced by their logarithms, which keeps them positive.
Eigen::VectorXd to_free(Model model, Eigen::VectorXd c) {
  c[1] = std::log(c[1]);
  if (model == Model::exponential_gaussian) c[5] = std::log(c[5]);
  return c;
}
Eigen::VectorXd from_free(Model model, Eigen::VectorXd x) {
  x[1] = std::exp(std::min(x[1], max_exponent));
  if (model == Model::exponential_gaussian) x[5] = std::exp(std::min(x[5], max_exponent));
  return x;
}

struct Terms {
  double rise, gaussian, shift, offset;  // exp(-c2(tau+c3)), exp(-(tau-c5)^2/2c6), tau+c3, tau-c5
};
Terms terms(const Eigen::VectorXd& c, double tau, bool with_gaussian) {
  Terms t{};
  t.shift = tau + c[2];
  t.rise = std::exp(std::min(-c[1] * t.shift, max_exponent));
  if (with_gaussian) {
    t.offset = tau - c[4];
    t.gaussian = std::exp(std::max(-t.offset * t.offset / (2.0 * c[5]), -max_exponent));
  }
  return t;
}

double scaled_model(const Eigen::VectorXd& c, double tau, bool with_gaussian) {
  const Terms t = terms(c, tau, with_gaussian);
  return c[0] * (1.0 - t.rise) + (with_gaussian ? c[3] * t.gaussian : 0.0);
}

// Row of d(model)/d(c) in scaled parameters.
void scaled_gradient(const Eigen::VectorXd& c, double tau, bool with_gaussian, Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> row) {
  const Terms t = terms(c, tau, with_gaussian);
  row[0] = 1.0 - t.rise;
  row[1] = c[0] * t.rise * t.shift;
  row[2] = c[0] * t.rise * c[1];
  if (with_gaussian) {
    row[3] = t.gaussian;
    row[4] = c[3] * t.gaussian * t.offset / c[5];
    row[5] = c[3] * t.gaussian * t.offset * t.offset / (2.0 * c[5] * c[5]);
  }
}

struct Residuals {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;

  const ScaledHistory& history;
  Model model;

  [[nodiscard]] int values() const { return static_cast<int>(history.tau.size()); }
  [[nodiscard]] int inputs() const { return static_cast<int>(parameter_count(model)); }

  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& residual) const {
    const Eigen::VectorXd c = from_free(model, x);
    const bool g = model == Model::exponential_gaussian;
    for (Eigen::Index i = 0; i < history.tau.size(); ++i) residual[i] = scaled_model(c, history.tau[i], g) - history.v[i];
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& jacobian) const {
    const Eigen::VectorXd c = from_free(model, x);
    const bool g = model == Model::exponential_gaussian;
    for (Eigen::Index i = 0; i < history.tau.size(); ++i) scaled_gradient(c, history.tau[i], g, jacobian.row(i));
    jacobian.col(1) *= c[1];  // chain rule through c2 = exp(x2)
    if (g) jacobian.col(5) *= c[5];
    return 0;
  }
};

struct Attempt {
  Eigen::VectorXd c;  // scaled parameters
  double rss = infinity;
  bool converged = false;
};

Attempt minimise(Model model, const ScaledHistory& h, const Eigen::VectorXd& scaled_start, int max_evaluations) {
  Residuals functor{h, model};
  Eigen::LevenbergMarquardt<Residuals> lm(functor);
  lm.parameters.ftol = 1e-14;
  lm.parameters.xtol = 1e-14;
  lm.parameters.maxfev = max_evaluations;
  Eigen::VectorXd x = to_free(model, scaled_start);
  const auto status = lm.minimize(x);
  Attempt a;
  a.c = from_free(model, x);
  Eigen::VectorXd residual(h.tau.size());
  functor(x, residual);
  a.rss = residual.allFinite() && a.c.allFinite() ? residual.squaredNorm() : infinity;
  using namespace Eigen::LevenbergMarquardtSpace;
  // Statuses 6-8 mean "cannot improve at machine precision": converged for our purposes.
  a.converged = status == RelativeReductionTooSmall || status == RelativeErrorTooSmall ||
                status == RelativeErrorAndReductionTooSmall || status == CosinusTooSmall ||
                status == FtolTooSmall || status == XtolTooSmall || status == GtolTooSmall;
  return a;
}

// For fixed (c2, c3) the exponential model is linear in c1: solve for it.
double best_amplitude(const ScaledHistory& h, double c2, double c3) {
  double num = 0.0, den = 0.0;
  for (Eigen::Index i = 0; i < h.tau.size(); ++i) {
    const double basis = 1.0 - std::exp(std::min(-c2 * (h.tau[i] + c3), max_exponent));
    num += basis * h.v[i];
    den += basis * basis;
  }
  return den > 0.0 ? num / den : h.v[h.v.size() - 1];
}

std::vector<Eigen::VectorXd> exponential_starts(const ScaledHistory& h) {
  // Rise rate from the time the history first reaches 63% of its final level.
  const Eigen::Index n = h.v.size();
  const Eigen::Index tail = std::max<Eigen::Index>(1, n / 10);
  const double level = h.v.tail(tail).mean();
  const double t0 = h.tau[0], span = std::max(h.tau[n - 1] - t0, 1e-12);
  double tau63 = span;
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::abs(h.v[i] - h.v[0]) >= 0.632 * std::abs(level - h.v[0])) {
      tau63 = std::max(h.tau[i] - t0, span / static_cast<double>(n));
      break;
    }
  std::vector<Eigen::VectorXd> starts;
  for (const double rate : {1.0 / tau63, 3.0 / tau63, 0.3 / tau63, 10.0 / span, 1.0 / span, 30.0 / span})
    for (const double c3 : {-t0, 0.0}) {
      Eigen::VectorXd c(3);
      c << best_amplitude(h, rate, c3), rate, c3;
      starts.push_back(c);
    }
  return starts;
}

std::vector<Eigen::VectorXd> gaussian_starts(const ScaledHistory& h, const Eigen::VectorXd& exponential) {
  // Bumps are placed where the exponential fit misses most, and at the history's extreme.
  const Eigen::Index n = h.v.size();
  Eigen::VectorXd misfit(n);
  for (Eigen::Index i = 0; i < n; ++i) misfit[i] = h.v[i] - scaled_model(exponential, h.tau[i], false);
  Eigen::Index worst = 0, extreme = 0;
  misfit.cwiseAbs().maxCoeff(&worst);
  h.v.cwiseAbs().maxCoeff(&extreme);
  const double span = std::max(h.tau[n - 1] - h.tau[0], 1e-12);
  std::vector<Eigen::VectorXd> starts;
  for (const Eigen::Index centre : {worst, extreme})
    for (const double width : {0.05 * span, 0.15 * span, 0.4 * span})
      for (const bool refit_rise : {false, true}) {
        Eigen::VectorXd c(6);
        c.head<3>() = exponential;
        if (refit_rise) {  // the bump may have dragged the rise: restart it slower and lower
          c[1] = exponential[1] * 0.5;
          c[0] = h.v.tail(std::max<Eigen::Index>(1, n / 10)).mean();
        }
        c[3] = h.v[centre] - scaled_model(c, h.tau[centre], false);
        if (c[3] == 0.0) c[3] = 1e-3;
        c[4] = h.tau[centre];
        c[5] = width * width;
        starts.push_back(c);
      }
  return starts;
}

void validate(std::span<const double> times, std::span<const double> values) {
  if (times.size() != values.size())
    throw std::invalid_argument("history fit: " + std::to_string(times.size()) + " times but " +
                                std::to_string(values.size()) + " values");
  if (times.empty()) throw std::invalid_argument("history fit: the history is empty");
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || !std::isfinite(values[i]))
      throw std::invalid_argument("history fit: sample " + std::to_string(i) + " is not finite");
    if (i > 0 && !(times[i] > times[i - 1]))
      throw std::invalid_argument("history fit: times must increase strictly (sample " + std::to_string(i) + ")");
  }
}

ModelFit finish(Model model, const ScaledHistory& h, const Attempt& best, int starts) {
  const auto n = static_cast<double>(h.tau.size());
  const auto p = static_cast<Eigen::Index>(parameter_count(model));
  const Eigen::VectorXd d = unit_factors(model, h);
  ModelFit fit;
  fit.model = model;
  fit.parameters = d.cwiseProduct(best.c);
  fit.residual_sum_of_squares = best.rss * h.value_scale * h.value_scale;
  fit.converged = best.converged;
  fit.starts_tried = starts;

  Eigen::MatrixXd jacobian(h.tau.size(), p);
  for (Eigen::Index i = 0; i < h.tau.size(); ++i)
    scaled_gradient(best.c, h.tau[i], model == Model::exponential_gaussian, jacobian.row(i));
  const Eigen::MatrixXd normal = jacobian.transpose() * jacobian;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(normal);
  const double largest = eigen.eigenvalues().maxCoeff();
  const double dof = n - static_cast<double>(p);
  if (dof <= 0.0 || !(eigen.eigenvalues().minCoeff() > largest * 1e-13) || !normal.allFinite()) {
    fit.covariance = Eigen::MatrixXd::Constant(p, p, infinity);
  } else {
    const double variance = fit.residual_sum_of_squares / dof;
    const Eigen::MatrixXd inverse =
        eigen.eigenvectors() * eigen.eigenvalues().cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
    fit.covariance = variance / (h.value_scale * h.value_scale) * d.asDiagonal() * inverse * d.asDiagonal();
  }
  // A perfect fit has RSS ~ 0 and ln(0) = -inf; floor it at round-off level of the values so
  // two perfect fits compare by their parameter penalties alone.
  const double floor = n * std::pow(1e-12 * h.value_scale, 2);
  const double k = static_cast<double>(p);
  const double correction = n - k - 1.0 > 0.0 ? 2.0 * k * (k + 1.0) / (n - k - 1.0) : infinity;
  const double misfit = n * std::log(std::max(fit.residual_sum_of_squares, floor) / n);
  fit.aicc = misfit + 2.0 * k + correction;
  fit.bic = misfit + k * std::log(n);
  return fit;
}

ModelFit fit_scaled(Model model, const ScaledHistory& h, const FitOptions& options,
                    const std::vector<Eigen::VectorXd>& starts) {
  Attempt best;
  for (const auto& start : starts) {
    if (!start.allFinite() || start[1] <= 0.0 || (model == Model::exponential_gaussian && start[5] <= 0.0)) continue;
    const Attempt a = minimise(model, h, start, options.max_evaluations_per_start);
    // A converged attempt beats any unconverged one; among equals the lower RSS wins.
    if ((a.converged && !best.converged) || (a.converged == best.converged && a.rss < best.rss)) best = a;
  }
  if (best.c.size() == 0) throw std::invalid_argument("history fit: no valid start (C2 and C6 must be positive)");
  return finish(model, h, best, static_cast<int>(starts.size()));
}

std::string format(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

}  // namespace detail

std::size_t parameter_count(Model model) { return model == Model::exponential ? 3 : 6; }

const char* model_name(Model model) {
  return model == Model::exponential ? "exponential" : "exponential+gaussian";
}

double evaluate(Model model, const Eigen::VectorXd& c, double t) {
  if (static_cast<std::size_t>(c.size()) != parameter_count(model))
    throw std::invalid_argument(std::string("evaluate: the ") + model_name(model) + " model takes " +
                                std::to_string(parameter_count(model)) + " parameters, got " + std::to_string(c.size()));
  return detail::scaled_model(c, t, model == Model::exponential_gaussian);
}

Eigen::VectorXd ModelFit::standard_errors() const { return covariance.diagonal().cwiseSqrt(); }

ModelFit fit_model(Model model, std::span<const double> times, std::span<const double> values,
                   const FitOptions& options, const Eigen::VectorXd& start) {
  detail::validate(times, values);
  const std::size_t p = parameter_count(model);
  if (times.size() < p + 1)
    throw std::invalid_argument(std::string("history fit: the ") + model_name(model) + " model needs at least " +
                                std::to_string(p + 1) + " points, got " + std::to_string(times.size()));
  const detail::ScaledHistory h = detail::rescale(times, values);
  const Eigen::VectorXd d = detail::unit_factors(model, h);
  if (start.size() > 0) {
    if (static_cast<std::size_t>(start.size()) != p)
      throw std::invalid_argument("history fit: the start has " + std::to_string(start.size()) + " parameters, the " +
                                  model_name(model) + " model " + std::to_string(p));
    return detail::fit_scaled(model, h, options, {start.cwiseQuotient(d)});
  }
  const ModelFit rise = detail::fit_scaled(Model::exponential, h, options, detail::exponential_starts(h));
  if (model == Model::exponential) return rise;
  const Eigen::VectorXd rise_scaled = rise.parameters.cwiseQuotient(detail::unit_factors(Model::exponential, h));
  return detail::fit_scaled(model, h, options, detail::gaussian_starts(h, rise_scaled));
}

HistoryFit fit_history(std::span<const double> times, std::span<const double> values, const FitOptions& options) {
  detail::validate(times, values);
  HistoryFit result;
  result.point_count = times.size();
  result.t_max = times.back();
  result.asymptote = detail::not_a_number;
  result.asymptote_stderr = detail::not_a_number;
  const std::size_t n = times.size();
  if (n < parameter_count(Model::exponential) + 1) {
    result.problems.push_back("too few points: " + std::to_string(n) + " samples cannot constrain 3 parameters");
    return result;
  }
  if (std::all_of(values.begin(), values.end(), [&](double y) { return y == values.front(); })) {
    result.problems.push_back("flat history: every sample equals " + detail::format(values.front()));
    return result;
  }
  result.exponential = fit_model(Model::exponential, times, values, options);
  result.chosen = result.exponential;
  if (options.allow_gaussian && n >= parameter_count(Model::exponential_gaussian) + 2) {
    const detail::ScaledHistory h = detail::rescale(times, values);
    const Eigen::VectorXd rise_scaled =
        result.exponential->parameters.cwiseQuotient(detail::unit_factors(Model::exponential, h));
    result.with_gaussian =
        detail::fit_scaled(Model::exponential_gaussian, h, options, detail::gaussian_starts(h, rise_scaled));
    const ModelFit& bump = *result.with_gaussian;
    const double spacing = (times.back() - times.front()) / static_cast<double>(n - 1);
    const bool identifiable = bump.covariance.allFinite();
    const bool resolved = identifiable && std::sqrt(bump.parameters[5]) >= options.min_bump_width_in_samples * spacing &&
                          bump.parameters[4] >= times.front() && bump.parameters[4] <= times.back() &&
                          std::abs(bump.parameters[3]) > 2.0 * std::sqrt(bump.covariance(3, 3));
    const auto score = [&](const ModelFit& f) { return options.criterion == Criterion::bic ? f.bic : f.aicc; };
    if (bump.converged && resolved && score(bump) < score(*result.exponential))
      result.chosen = result.with_gaussian;
  }

  const ModelFit& fit = *result.chosen;
  result.asymptote = fit.parameters[0];
  result.asymptote_stderr = std::sqrt(fit.covariance(0, 0));
  const std::size_t p = parameter_count(fit.model);
  if (n < p + options.min_extra_points)
    result.problems.push_back("too few points: " + std::to_string(n) + " samples for " + std::to_string(p) +
                              " parameters (need " + std::to_string(p + options.min_extra_points) + ")");
  if (!fit.converged) result.problems.push_back("the Levenberg-Marquardt fit did not converge");
  const double saturation = fit.parameters[1] * result.t_max;
  if (saturation < options.min_saturation)
    result.problems.push_back("history too short: it covers C2*t_max = " + detail::format(saturation) +
                              " e-folding times, so C1 is extrapolated far beyond the data");
  if (!std::isfinite(result.asymptote_stderr))
    result.problems.push_back("C1 is not identifiable (singular covariance)");
  else if (result.asymptote_stderr > options.max_relative_stderr * std::abs(result.asymptote))
    result.problems.push_back("C1 is poorly constrained: standard error " + detail::format(result.asymptote_stderr) +
                              " against |C1| = " + detail::format(std::abs(result.asymptote)));
  result.trustworthy = result.problems.empty();
  return result;
}

double HistoryFit::predict(double t) const {
  if (!chosen) throw std::logic_error("history fit: no model was fitted, so there is nothing to predict");
  return evaluate(chosen->model, chosen->parameters, t);
}

double HistoryFit::predict_stderr(double t) const {
  if (!chosen) throw std::logic_error("history fit: no model was fitted, so there is nothing to predict");
  Eigen::RowVectorXd gradient(chosen->parameters.size());
  detail::scaled_gradient(chosen->parameters, t, chosen->model == Model::exponential_gaussian, gradient);
  return std::sqrt((gradient * chosen->covariance * gradient.transpose())(0, 0));
}

namespace {
nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }
nlohmann::json model_json(const ModelFit& fit) {
  nlohmann::json parameters = nlohmann::json::array(), errors = nlohmann::json::array();
  const Eigen::VectorXd se = fit.standard_errors();
  for (Eigen::Index i = 0; i < fit.parameters.size(); ++i) {
    parameters.push_back(number_or_null(fit.parameters[i]));
    errors.push_back(number_or_null(se[i]));
  }
  return {{"model", model_name(fit.model)}, {"parameters", parameters}, {"standard_errors", errors},
          {"rss", fit.residual_sum_of_squares}, {"bic", number_or_null(fit.bic)}, {"aicc", number_or_null(fit.aicc)},
          {"converged", fit.converged}};
}
}  // namespace

nlohmann::json to_json(const HistoryFit& fit) {
  nlohmann::json out = {{"points", fit.point_count}, {"t_max", fit.t_max},
                        {"dv_inf", number_or_null(fit.asymptote)}, {"dv_inf_stderr", number_or_null(fit.asymptote_stderr)},
                        {"trustworthy", fit.trustworthy}, {"problems", fit.problems}};
  out["chosen"] = fit.chosen ? model_json(*fit.chosen) : nlohmann::json();
  return out;
}

}  // namespace deflect::extrapolate
