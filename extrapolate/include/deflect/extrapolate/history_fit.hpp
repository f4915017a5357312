#pragma once
// Extrapolation of a run's ΔV(t) (or β(t)) history to t → ∞ (Kumamoto et al. 2022, eq. 8):
//
//   y(t) = C1 [1 − exp(−C2 (t + C3))] + C4 exp(−(t − C5)² / (2 C6)),   C2 > 0, C6 > 0,
//
// so y(∞) = C1. The Gaussian bump models the early local maximum porous targets show; it is
// kept only when an information criterion (BIC, or AICc) says it earns its three extra parameters.
// Fits are Levenberg–Marquardt (Eigen's MINPACK port) from several automatic starts, on
// internally rescaled time and value so the same tolerances work for cm/s and for β ~ 3.
#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace deflect::extrapolate {

enum class Model { exponential, exponential_gaussian };

[[nodiscard]] std::size_t parameter_count(Model model);  ///< 3 or 6
[[nodiscard]] const char* model_name(Model model);

/// y(t) for parameters (C1, C2, C3[, C4, C5, C6]) in natural units.
[[nodiscard]] double evaluate(Model model, const Eigen::VectorXd& parameters, double t);

/// How the two models are compared. BIC is the default: the bump's centre and width are
/// searched over the whole history, so in pure noise it finds a better-than-chance bump that
/// AICc's smaller penalty (≈2 per parameter) tends to accept.
enum class Criterion { bic, aicc };

struct FitOptions {
  bool allow_gaussian = true;
  Criterion criterion = Criterion::bic;
  /// A history shorter than this many e-folding times (C2·t_max) is extrapolated too far.
  double min_saturation = 1.0;
  /// Fewer than parameter_count + this many points leaves the fit untrustworthy.
  std::size_t min_extra_points = 3;
  /// Relative standard error of C1 above which the fit is untrustworthy.
  double max_relative_stderr = 0.5;
  int max_evaluations_per_start = 2000;
  /// The bump is admitted only if resolved: its width sqrt(C6) spans at least this many mean
  /// sample spacings, its peak C5 lies inside the history, and |C4| exceeds twice its
  /// standard error. A narrower "bump" fits one noise spike, not an early maximum.
  double min_bump_width_in_samples = 1.0;
};

struct ModelFit {
  Model model = Model::exponential;
  Eigen::VectorXd parameters;  ///< C1..C3 or C1..C6, natural units
  Eigen::MatrixXd covariance;  ///< s²(JᵀJ)⁻¹ as scipy.optimize.curve_fit reports it; +inf where singular
  double residual_sum_of_squares = 0.0;
  double aicc = 0.0;  ///< corrected Akaike information criterion
  double bic = 0.0;   ///< Bayesian information criterion, n ln(RSS/n) + k ln n
  bool converged = false;
  int starts_tried = 0;
  [[nodiscard]] Eigen::VectorXd standard_errors() const;
};

struct HistoryFit {
  std::size_t point_count = 0;
  double t_max = 0.0;
  std::optional<ModelFit> exponential;
  std::optional<ModelFit> with_gaussian;
  std::optional<ModelFit> chosen;  ///< the model the criterion prefers (absent when no fit was possible)
  double asymptote = 0.0;          ///< C1 = y(∞) of the chosen model; NaN without a fit
  double asymptote_stderr = 0.0;   ///< its standard error; NaN without a fit
  bool trustworthy = false;
  std::vector<std::string> problems;  ///< why it is not trustworthy, one sentence each

  /// y(t) of the chosen model; throws std::logic_error when there is none.
  [[nodiscard]] double predict(double t) const;
  /// Delta-method standard error of predict(t).
  [[nodiscard]] double predict_stderr(double t) const;
};

/// Fits both models and picks one. Throws std::invalid_argument for malformed input (sizes
/// differ, non-finite values, times not strictly increasing); an input that is well formed
/// but cannot support a fit (too few points, a flat history) returns trustworthy == false
/// with the reason in `problems` instead.
[[nodiscard]] HistoryFit fit_history(std::span<const double> times, std::span<const double> values,
                                     const FitOptions& options = {});

/// One model only, from the given start (natural units) or automatic starts when empty.
[[nodiscard]] ModelFit fit_model(Model model, std::span<const double> times, std::span<const double> values,
                                 const FitOptions& options = {}, const Eigen::VectorXd& start = {});

/// Summary the campaign stores per run: model, parameters, standard errors, dV_inf ± stderr,
/// trustworthiness and problems (NaN/inf written as null).
[[nodiscard]] nlohmann::json to_json(const HistoryFit& fit);

}  // namespace deflect::extrapolate
