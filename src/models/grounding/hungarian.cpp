#include "models/grounding/hungarian.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/base/error.h"

namespace higs {
namespace {

// Square-or-wide case (n <= m): every row is assigned. Row i is added by a
// Dijkstra-like search for the shortest augmenting path in the reduced costs
// a[i][j] - u[i] - v[j] >= 0; the potentials u, v are then raised so that
// reduced costs stay non-negative and are zero on the matched pairs.
// Index 0 of the column arrays is a virtual column that holds the row being
// inserted.
std::vector<int64_t> hungarian_wide(const std::vector<double>& a, int64_t n, int64_t m) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(size_t(n + 1), 0.0), v(size_t(m + 1), 0.0);
  std::vector<int64_t> row_of_col(size_t(m + 1), 0), way(size_t(m + 1), 0);
  for (int64_t i = 1; i <= n; ++i) {
    row_of_col[0] = i;
    int64_t j0 = 0;
    std::vector<double> min_reduced(size_t(m + 1), inf);
    std::vector<char> visited(size_t(m + 1), 0);
    do {
      visited[size_t(j0)] = 1;
      const int64_t i0 = row_of_col[size_t(j0)];
      double delta = inf;
      int64_t j1 = 0;
      const double* row = a.data() + (i0 - 1) * m;
      for (int64_t j = 1; j <= m; ++j) {
        if (visited[size_t(j)]) continue;
        const double reduced = row[j - 1] - u[size_t(i0)] - v[size_t(j)];
        if (reduced < min_reduced[size_t(j)]) {
          min_reduced[size_t(j)] = reduced;
          way[size_t(j)] = j0;
        }
        if (min_reduced[size_t(j)] < delta) {
          delta = min_reduced[size_t(j)];
          j1 = j;
        }
      }
      for (int64_t j = 0; j <= m; ++j) {
        if (visited[size_t(j)]) {
          u[size_t(row_of_col[size_t(j)])] += delta;
          v[size_t(j)] -= delta;
        } else {
          min_reduced[size_t(j)] -= delta;
        }
      }
      j0 = j1;
    } while (row_of_col[size_t(j0)] != 0);
    // Flip the augmenting path back to the virtual column.
    do {
      const int64_t j1 = way[size_t(j0)];
      row_of_col[size_t(j0)] = row_of_col[size_t(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int64_t> col_of_row(size_t(n), -1);
  for (int64_t j = 1; j <= m; ++j) {
    if (row_of_col[size_t(j)] > 0) col_of_row[size_t(row_of_col[size_t(j)] - 1)] = j - 1;
  }
  return col_of_row;
}

}  // namespace

Assignment linear_sum_assignment(const std::vector<double>& cost, int64_t rows, int64_t cols) {
  if (rows < 0 || cols < 0 || int64_t(cost.size()) != rows * cols) {
    throw Error("linear_sum_assignment: cost has " + std::to_string(cost.size()) + " entries, expected " +
                std::to_string(rows) + " x " + std::to_string(cols));
  }
  for (size_t k = 0; k < cost.size(); ++k) {
    if (!std::isfinite(cost[k])) {
      throw Error("linear_sum_assignment: cost[" + std::to_string(int64_t(k) / std::max<int64_t>(cols, 1)) + "][" +
                  std::to_string(int64_t(k) % std::max<int64_t>(cols, 1)) + "] is not finite");
    }
  }
  Assignment out;
  if (rows == 0 || cols == 0) return out;
  if (rows <= cols) {
    const std::vector<int64_t> col_of_row = hungarian_wide(cost, rows, cols);
    for (int64_t i = 0; i < rows; ++i) {
      out.rows.push_back(i);
      out.cols.push_back(col_of_row[size_t(i)]);
    }
  } else {
    // Tall: assign every column on the transpose, then sort by row.
    std::vector<double> t(cost.size());
    for (int64_t i = 0; i < rows; ++i)
      for (int64_t j = 0; j < cols; ++j) t[size_t(j * rows + i)] = cost[size_t(i * cols + j)];
    const std::vector<int64_t> row_of_col = hungarian_wide(t, cols, rows);
    std::vector<std::pair<int64_t, int64_t>> pairs;
    for (int64_t j = 0; j < cols; ++j) pairs.emplace_back(row_of_col[size_t(j)], j);
    std::sort(pairs.begin(), pairs.end());
    for (const auto& [i, j] : pairs) {
      out.rows.push_back(i);
      out.cols.push_back(j);
    }
  }
  for (size_t k = 0; k < out.rows.size(); ++k) out.cost += cost[size_t(out.rows[k] * cols + out.cols[k])];
  return out;
}

}  // namespace higs
