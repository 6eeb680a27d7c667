#pragma once
// The standard DIRECT test suite (Jones et al. 1993; Gablonsky's DIRECT 2.0 guide):
// definitions, domains and known global minima. Shared by the tests and benchmarks.
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

namespace alcal::suite {

struct TestFunction {
  std::string name;
  Eigen::VectorXd lower, upper;
  double f_min;
  double (*f)(const Eigen::VectorXd&);
};

template <int M>
double shekel(const Eigen::VectorXd& x) {
  static const double a[10][4] = {{4, 4, 4, 4}, {1, 1, 1, 1},    {8, 8, 8, 8}, {6, 6, 6, 6},
                                  {3, 7, 3, 7}, {2, 9, 2, 9},    {5, 5, 3, 3}, {8, 1, 8, 1},
                                  {6, 2, 6, 2}, {7, 3.6, 7, 3.6}};
  static const double c[10] = {0.1, 0.2, 0.2, 0.4, 0.4, 0.6, 0.3, 0.7, 0.5, 0.5};
  double s = 0;
  for (int i = 0; i < M; ++i) {
    double d = c[i];
    for (int j = 0; j < 4; ++j) d += (x[j] - a[i][j]) * (x[j] - a[i][j]);
    s -= 1.0 / d;
  }
  return s;
}

inline double hartman3(const Eigen::VectorXd& x) {
  static const double alpha[4] = {1, 1.2, 3, 3.2};
  static const double A[4][3] = {{3, 10, 30}, {0.1, 10, 35}, {3, 10, 30}, {0.1, 10, 35}};
  static const double P[4][3] = {{0.3689, 0.1170, 0.2673},
                                 {0.4699, 0.4387, 0.7470},
                                 {0.1091, 0.8732, 0.5547},
                                 {0.03815, 0.5743, 0.8828}};
  double s = 0;
  for (int i = 0; i < 4; ++i) {
    double e = 0;
    for (int j = 0; j < 3; ++j) e += A[i][j] * (x[j] - P[i][j]) * (x[j] - P[i][j]);
    s -= alpha[i] * std::exp(-e);
  }
  return s;
}

inline double hartman6(const Eigen::VectorXd& x) {
  static const double alpha[4] = {1, 1.2, 3, 3.2};
  static const double A[4][6] = {{10, 3, 17, 3.5, 1.7, 8},
                                 {0.05, 10, 17, 0.1, 8, 14},
                                 {3, 3.5, 1.7, 10, 17, 8},
                                 {17, 8, 0.05, 10, 0.1, 14}};
  static const double P[4][6] = {{0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886},
                                 {0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991},
                                 {0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650},
                                 {0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381}};
  double s = 0;
  for (int i = 0; i < 4; ++i) {
    double e = 0;
    for (int j = 0; j < 6; ++j) e += A[i][j] * (x[j] - P[i][j]) * (x[j] - P[i][j]);
    s -= alpha[i] * std::exp(-e);
  }
  return s;
}

inline double branin(const Eigen::VectorXd& v) {
  const double pi = 3.14159265358979323846, x = v[0], y = v[1];
  const double t = y - 5.1 / (4 * pi * pi) * x * x + 5 / pi * x - 6;
  return t * t + 10 * (1 - 1 / (8 * pi)) * std::cos(x) + 10;
}

inline double goldstein_price(const Eigen::VectorXd& v) {
  const double x = v[0], y = v[1];
  const double a =
      1 + (x + y + 1) * (x + y + 1) * (19 - 14 * x + 3 * x * x - 14 * y + 6 * x * y + 3 * y * y);
  const double b = 30 + (2 * x - 3 * y) * (2 * x - 3 * y) *
                            (18 - 32 * x + 12 * x * x + 48 * y - 36 * x * y + 27 * y * y);
  return a * b;
}

inline double six_hump_camel(const Eigen::VectorXd& v) {
  const double x = v[0], y = v[1];
  return (4 - 2.1 * x * x + x * x * x * x / 3) * x * x + x * y + (-4 + 4 * y * y) * y * y;
}

inline double shubert(const Eigen::VectorXd& v) {
  double a = 0, b = 0;
  for (int i = 1; i <= 5; ++i) {
    a += i * std::cos((i + 1) * v[0] + i);
    b += i * std::cos((i + 1) * v[1] + i);
  }
  return a * b;
}

inline Eigen::VectorXd constant(int n, double v) { return Eigen::VectorXd::Constant(n, v); }

inline std::vector<TestFunction> all() {
  return {
      {"shekel5", constant(4, 0), constant(4, 10), -10.1531996790582, shekel<5>},
      {"shekel7", constant(4, 0), constant(4, 10), -10.4029405668187, shekel<7>},
      {"shekel10", constant(4, 0), constant(4, 10), -10.5364098166920, shekel<10>},
      {"hartman3", constant(3, 0), constant(3, 1), -3.86278214782076, hartman3},
      {"hartman6", constant(6, 0), constant(6, 1), -3.32236801141551, hartman6},
      {"branin", Eigen::Vector2d(-5, 0), Eigen::Vector2d(10, 15), 0.397887357729739, branin},
      {"goldstein_price", constant(2, -2), constant(2, 2), 3.0, goldstein_price},
      {"six_hump_camel", Eigen::Vector2d(-3, -2), Eigen::Vector2d(3, 2), -1.03162845348988,
       six_hump_camel},
      {"shubert", constant(2, -10), constant(2, 10), -186.730908831024, shubert},
  };
}

}  // namespace alcal::suite
