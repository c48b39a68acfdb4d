// The assignment solver against brute force on small matrices and against
// SciPy's linear_sum_assignment (Debian's python3-scipy) on random
// rectangular ones; the test skips the SciPy part when it is absent.
#include "models/grounding/hungarian.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

double brute_force_cost(const std::vector<double>& c, int64_t rows, int64_t cols) {
  // Permute the larger side; take the first min(rows, cols) entries.
  const bool wide = rows <= cols;
  const int64_t small = wide ? rows : cols, large = wide ? cols : rows;
  std::vector<int64_t> perm(static_cast<size_t>(large));
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e300;
  do {
    double s = 0;
    for (int64_t k = 0; k < small; ++k) {
      s += wide ? c[size_t(k * cols + perm[size_t(k)])] : c[size_t(perm[size_t(k)] * cols + k)];
    }
    best = std::min(best, s);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

void expect_valid(const Assignment& a, int64_t rows, int64_t cols) {
  ASSERT_EQ(int64_t(a.rows.size()), std::min(rows, cols));
  std::vector<char> used_row(size_t(rows), 0), used_col(size_t(cols), 0);
  for (size_t k = 0; k < a.rows.size(); ++k) {
    if (k) {
      EXPECT_LT(a.rows[k - 1], a.rows[k]);
    }
    EXPECT_FALSE(used_row[size_t(a.rows[k])]++);
    EXPECT_FALSE(used_col[size_t(a.cols[k])]++);
  }
}

TEST(Hungarian, MatchesBruteForceOnSmallRectangularMatrices) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 5.0);
  for (int trial = 0; trial < 60; ++trial) {
    const int64_t rows = 1 + trial % 6, cols = 1 + (trial / 6) % 6;
    std::vector<double> c(size_t(rows * cols));
    for (auto& v : c) v = trial % 5 == 0 ? std::round(u(rng)) : u(rng);  // some ties
    const Assignment a = linear_sum_assignment(c, rows, cols);
    expect_valid(a, rows, cols);
    EXPECT_NEAR(a.cost, brute_force_cost(c, rows, cols), 1e-9) << rows << "x" << cols;
  }
}

TEST(Hungarian, EmptyAndInvalidInput) {
  EXPECT_TRUE(linear_sum_assignment({}, 0, 4).rows.empty());
  EXPECT_TRUE(linear_sum_assignment({}, 3, 0).rows.empty());
  EXPECT_THROW(linear_sum_assignment({1.0, 2.0}, 2, 2), Error);
  try {
    linear_sum_assignment({1.0, std::nan(""), 0.0, 1.0}, 2, 2);
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cost[0][1]"), std::string::npos) << e.what();
  }
}

TEST(Hungarian, AgreesWithScipyOnRandomMatrices) {
  const std::string python = "/usr/bin/python3";
  if (test::run_command(python + " -c 'import scipy.optimize'").exit_code != 0) {
    GTEST_SKIP() << python << " with SciPy (Debian python3-scipy) not available";
  }
  const std::string dir = test::temp_dir("hungarian_scipy");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  struct Case {
    int64_t rows, cols;
    std::vector<double> cost;
  };
  std::vector<Case> cases;
  std::ostringstream file;
  file.precision(17);
  for (int trial = 0; trial < 40; ++trial) {
    Case c{1 + int64_t(rng() % 40), 1 + int64_t(rng() % 40), {}};
    c.cost.resize(size_t(c.rows * c.cols));
    for (auto& v : c.cost) v = u(rng) - (trial % 3 == 0 ? 5.0 : 0.0);
    file << c.rows << " " << c.cols;
    for (double v : c.cost) file << " " << v;
    file << "\n";
    cases.push_back(std::move(c));
  }
  write_file_atomic(dir + "/cases.txt", file.str());
  const std::string script =
      "import sys, numpy as np\n"
      "from scipy.optimize import linear_sum_assignment\n"
      "out = open(sys.argv[2], 'w')\n"
      "for line in open(sys.argv[1]):\n"
      "    v = line.split(); r, c = int(v[0]), int(v[1])\n"
      "    m = np.array([float(x) for x in v[2:]]).reshape(r, c)\n"
      "    i, j = linear_sum_assignment(m)\n"
      "    out.write('%.17g %s\\n' % (m[i, j].sum(), ' '.join(map(str, j))))\n";
  write_file_atomic(dir + "/lsa.py", script);
  const auto r = test::run_command(python + " " + dir + "/lsa.py " + dir + "/cases.txt " + dir + "/scipy.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir + "/scipy.txt");
  for (const Case& c : cases) {
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    std::istringstream s(line);
    double scipy_cost = 0;
    s >> scipy_cost;
    std::vector<int64_t> scipy_cols;
    for (int64_t j; s >> j;) scipy_cols.push_back(j);
    const Assignment a = linear_sum_assignment(c.cost, c.rows, c.cols);
    expect_valid(a, c.rows, c.cols);
    EXPECT_NEAR(a.cost, scipy_cost, 1e-9 * std::max(1.0, std::abs(scipy_cost))) << c.rows << "x" << c.cols;
    // Continuous random costs: the optimum is unique, so the pairs agree too.
    EXPECT_EQ(a.cols, scipy_cols) << c.rows << "x" << c.cols;
  }
}

}  // namespace
}  // namespace higs
