// Order statistics: the rank rule robust estimates use, against a full sort,
// and Percentile against numpy's linear rule.
#include "core/stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace depthgrasp {
namespace {

TEST(OrderStatistic, IsTheValueOfRoundedRankInTheSortedValues) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uniform(-1, 1);
  for (size_t n : {1u, 2u, 3u, 4u, 5u, 10u, 49u, 50u, 149u, 1000u}) {
    std::vector<float> v(n);
    for (float& x : v) x = uniform(rng);
    std::vector<float> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    for (double p : {0.0, 0.02, 0.2, 0.5, 0.95, 1.0}) {
      std::vector<float> w = v;
      const size_t rank = static_cast<size_t>(std::floor(p * static_cast<double>(n - 1) + 0.5));
      EXPECT_EQ(OrderStatistic(w, p), sorted[rank]) << "n " << n << ", p " << p;
    }
  }
}

TEST(OrderStatistic, TheMedianOfAnEvenCountIsTheUpperOfTheMiddleTwo) {
  std::vector<double> v = {4, 1, 3, 2};
  EXPECT_EQ(OrderStatistic(v, 0.5), 3);
  std::vector<double> odd = {5, 1, 4, 2, 3};
  EXPECT_EQ(OrderStatistic(odd, 0.5), 3);
  // A sub-range, reordered in place.
  std::vector<int> r = {9, 8, 7, 1, 2, 3};
  EXPECT_EQ(OrderStatistic(r.begin(), r.begin() + 3, 0.5), 8);
  EXPECT_EQ((std::vector<int>{r.begin() + 3, r.end()}), (std::vector<int>{1, 2, 3}));
}

TEST(Percentile, InterpolatesAsNumpyDoes) {
  // numpy.percentile([1, 2, 3, 4], [25, 50, 90]) = 1.75, 2.5, 3.7.
  const std::vector<double> q = Percentiles({4, 1, 3, 2}, {0.25, 0.5, 0.9});
  EXPECT_DOUBLE_EQ(q[0], 1.75);
  EXPECT_DOUBLE_EQ(q[1], 2.5);
  EXPECT_NEAR(q[2], 3.7, 1e-12);
  EXPECT_DOUBLE_EQ(Percentile({1, NAN, 3}, 0.5), 2.0);  // non-finite values left out
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
}

}  // namespace
}  // namespace depthgrasp
