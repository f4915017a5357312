#pragma once
// `deflect analyze trends`: how ΔV∞ and β∞ depend on each input, by bootstrap regression (the
// paper's Monte Carlo regression: 10,000 resamples of the runs, slope mean ± sd per input).
#include "deflect/campaign/query.hpp"

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace deflect::campaign {

struct BootstrapSlope {
  std::size_t points = 0;
  double slope = 0.0;         ///< ordinary least squares on all points
  double intercept = 0.0;
  double mean = 0.0;          ///< of the bootstrap slopes
  double sd = 0.0;            ///< their standard deviation: the slope's uncertainty
  double low = 0.0;           ///< 2.5 % percentile of the bootstrap slopes
  double high = 0.0;          ///< 97.5 % percentile
  std::size_t resamples_used = 0;  ///< resamples whose x values were not all equal
  /// The 95 % interval excludes zero.
  [[nodiscard]] bool significant() const { return resamples_used > 0 && (low > 0.0 || high < 0.0); }
};

/// Pairs (x, y) are resampled with replacement `resamples` times; when y_sd is given (same size,
/// NaN or 0 for unknown), each resampled y is also perturbed by a normal draw of its standard
/// error, so uncertain extrapolations weigh in as such. Needs at least 3 points with distinct x;
/// throws std::invalid_argument otherwise.
[[nodiscard]] BootstrapSlope bootstrap_slope(std::span<const double> x, std::span<const double> y,
                                             std::span<const double> y_sd, std::size_t resamples, std::uint64_t seed);

struct TrendOptions {
  std::size_t resamples = 10'000;
  std::uint64_t seed = 20220701;
  bool perturb_by_stderr = true;
};

struct Trend {
  std::string input;           ///< axis name
  bool log10_input = false;    ///< the slope is per decade of the input
  std::string output;          ///< "delta_v_m_s" (ΔV∞) or "beta" (β∞)
  std::optional<BootstrapSlope> fit;  ///< empty when too few usable points
  std::string note;            ///< why there is no fit
};

/// True when the campaign declares `axis` logarithmic in any phase (phase configs or
/// /campaign/phases/*/axes of the stored config). Without any declared scale, an axis whose
/// positive values span more than two decades counts as logarithmic.
[[nodiscard]] bool axis_is_log(const db::CampaignRecord& campaign, const std::vector<db::PhaseRecord>& phases,
                               const std::string& axis, const std::vector<double>& values);

[[nodiscard]] std::vector<Trend> fit_trends(const std::vector<QueryRow>& rows, const db::CampaignRecord& campaign,
                                            const std::vector<db::PhaseRecord>& phases, const TrendOptions& options);

void write_trends(std::ostream& out, const std::vector<Trend>& trends, std::size_t runs, OutputFormat format);

/// Registers `deflect analyze trends` (called by add_query_commands).
void add_analyze_commands(CLI::App& app);

}  // namespace deflect::campaign
