#pragma once
#include "deflect/surrogate/regression_tree.hpp"

namespace deflect::surrogate::detail {

/// Throws std::invalid_argument for an empty, mismatched, non-finite or degenerate (fewer
/// than two samples, or all at one input point) training set; the message names the row.
void validate_training_set(const Matrix& inputs, const Eigen::VectorXd& targets);

}  // namespace deflect::surrogate::detail
