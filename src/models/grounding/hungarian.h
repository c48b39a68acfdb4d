// Minimum-cost assignment of a rectangular cost matrix (the Hungarian method,
// Kuhn 1955, in its shortest-augmenting-path form with dual potentials,
// O(r^2 c) for r <= c rows; see Crouse, "On implementing 2D rectangular
// assignment algorithms", IEEE TAES 2016). Used to match the grounding
// network's object proposals to the ground-truth objects (App. B.3).
//
// Contract as SciPy's linear_sum_assignment: min(rows, cols) pairs, every row
// and every column used at most once, the sum of their costs minimal; pairs
// sorted by row.
#pragma once
#include <cstdint>
#include <vector>

namespace higs {

struct Assignment {
  std::vector<int64_t> rows;  // ascending
  std::vector<int64_t> cols;  // cols[k] is matched to rows[k]
  double cost = 0;            // sum of the matched costs
};

// cost: row-major [rows, cols], every entry finite (throws higs::Error
// naming the first non-finite entry). rows or cols 0 gives no pairs.
Assignment linear_sum_assignment(const std::vector<double>& cost, int64_t rows, int64_t cols);

}  // namespace higs
