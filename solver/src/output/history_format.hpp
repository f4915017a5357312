#pragma once
// Internal: names and text formats shared by the history writer and its readers.
#include <span>
#include <string>
#include <vector>

#include "deflect/solver/output.hpp"

namespace deflect::solver::output::detail {

inline constexpr const char* history_group_name = "history";
inline constexpr const char* history_table_path = "/history/table";
inline constexpr int history_format_version = 1;

// "time [s],delta_v [m/s]\n"
std::string csv_header_line(const std::vector<HistoryWriter::Column>& columns);
// Shortest text that reads back to the identical double, comma separated, '\n' terminated.
std::string csv_row_line(std::span<const double> row);

}  // namespace deflect::solver::output::detail
