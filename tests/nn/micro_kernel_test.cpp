#include "alcal/nn/micro_kernel.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "alcal/core/rng.hpp"
#include "alcal/nn/adam.hpp"
#include "alcal/nn/mlp.hpp"
#include "isa_support.hpp"

using namespace alcal;
using alcal::test::ForcedIsa;

namespace {

std::vector<float> random_floats(std::size_t n, Rng& rng) {
  std::vector<float> v(n);
  for (float& x : v) x = float(rng.uniform(-1.0, 1.0));
  return v;
}

// Whether unit r of a column with stream `hash` is kept: the 32-bit words of the
// 64-bit draws mix64(hash + pair), low half first, as Mlp's scalar epilogue reads them.
bool kept(std::uint64_t hash, int r, std::uint32_t threshold) {
  const std::uint64_t word = mix64(hash + std::uint64_t(r / 2));
  const std::uint32_t half =
      r % 2 == 0 ? std::uint32_t(word & 0xffffffffu) : std::uint32_t(word >> 32);
  return half >= threshold;
}

enum class Epi { None, Bias, Relu, Dropout, Multiply };

// kernel_gemm against a triple loop in double with the epilogue written out, for one
// shape, one layout of B and one epilogue. Outputs whose pre-activation is within
// rounding of zero may take either side of the ReLU; they are not compared.
// Returns the kernel's outputs and derivatives (for comparing the variants' bits).
std::vector<float> check_against_double(int m, int n, int k, bool transposed_b, Epi epi, Rng& rng) {
  CAPTURE(m);
  CAPTURE(n);
  CAPTURE(k);
  CAPTURE(transposed_b);
  CAPTURE(int(epi));
  const long lda = m + 3, ldc = m + 1;  // padded strides: the kernel must respect them
  const long ldb = transposed_b ? n + 2 : k + 2;
  const std::vector<float> a = random_floats(std::size_t(lda * k), rng);
  const std::vector<float> b = random_floats(std::size_t(transposed_b ? ldb * k : ldb * n), rng);
  const std::vector<float> bias = random_floats(std::size_t(m), rng);
  const std::vector<float> mult = random_floats(std::size_t(ldc * n), rng);
  std::vector<std::uint64_t> hash(static_cast<std::size_t>(n));
  for (auto& h : hash) h = rng.next();
  const long b_inner = transposed_b ? ldb : 1, b_col = transposed_b ? 1 : ldb;
  KernelEpilogue e;
  std::vector<float> c(std::size_t(ldc * n), -7.0f), d(std::size_t(ldc * n), -7.0f);
  const std::uint32_t threshold = 0x60000000u;
  const float scale = 1.6f;
  if (epi != Epi::None && epi != Epi::Multiply) e.bias = bias.data();
  if (epi == Epi::Multiply) e.multiply = mult.data();
  if (epi == Epi::Relu || epi == Epi::Dropout) {
    e.relu = true;
    e.deriv = d.data();
  }
  if (epi == Epi::Dropout) {
    e.column_hash = hash.data();
    e.threshold = threshold;
    e.keep_scale = scale;
  }
  kernel_gemm(m, n, k, a.data(), lda, b.data(), b_inner, b_col, c.data(), ldc, e);
  int compared = 0;
  for (int j = 0; j < n; ++j)
    for (int r = 0; r < m; ++r) {
      double s = 0, size = 0;
      for (int i = 0; i < k; ++i) {
        const double t =
            double(a[std::size_t(r + i * lda)]) * double(b[std::size_t(i * b_inner + j * b_col)]);
        s += t;
        size += std::abs(t);
      }
      if (e.bias) {
        s += bias[std::size_t(r)];
        size += std::abs(bias[std::size_t(r)]);
      }
      if (e.multiply) {
        s *= mult[std::size_t(r + j * ldc)];
        size *= std::abs(mult[std::size_t(r + j * ldc)]);
      }
      const double tol = 1e-5 * (size + 1e-3);
      const std::size_t at = std::size_t(r + j * ldc);
      if (e.relu && std::abs(s) <= tol) continue;
      double g = 1;
      if (e.relu) {
        g = s > 0 ? 1.0 : 0.0;
        if (e.column_hash) g = s > 0 && kept(hash[std::size_t(j)], r, threshold) ? scale : 0.0;
        CHECK(d[at] == float(g));
      }
      const double expected = e.relu ? s * g : s;
      CHECK(std::abs(double(c[at]) - expected) <= tol * std::max(1.0, g));
      ++compared;
    }
  CHECK(compared > 0);
  // Padding rows between columns stay untouched.
  for (int j = 0; j < n; ++j) CHECK(c[std::size_t(m + j * ldc)] == -7.0f);
  c.insert(c.end(), d.begin(), d.end());
  return c;
}

}  // namespace

TEST_CASE("kernel_gemm equals a triple loop in double for the network's shapes and tails") {
  // Every variant this CPU runs (core/isa.hpp), the same inputs for each; the vector
  // variants (AVX2, AVX-512) must agree to the bit: the same FMA chains, the same epilogue.
  std::vector<std::vector<float>> vector_outputs;
  for (Isa isa : supported_isas()) {
    CAPTURE(isa_name(isa));
    const ForcedIsa forced(isa);
    Rng rng(21);
    std::vector<float> all;
    const int shapes[][2] = {{256, 7}, {128, 256}, {64, 128}, {7, 64}, {33, 5},
                             {17, 3},  {1, 1},     {9, 4},    {24, 2}, {31, 6}};
    for (const auto& s : shapes)
      for (int n : {1, 5, 6, 7, 10, 12, 13, 25, 40})
        for (bool transposed : {false, true})
          for (Epi epi : {Epi::None, Epi::Bias, Epi::Relu, Epi::Dropout, Epi::Multiply}) {
            const std::vector<float> out =
                check_against_double(s[0], n, s[1], transposed, epi, rng);
            all.insert(all.end(), out.begin(), out.end());
          }
    if (isa != Isa::Generic) vector_outputs.push_back(std::move(all));
  }
  for (const auto& out : vector_outputs) CHECK(out == vector_outputs.front());
}

TEST_CASE("dropout keeps units at the rate the threshold sets") {
  // Half of the units kept at threshold 2^31, over 200 columns x 256 units.
  for (Isa isa : supported_isas()) {
    CAPTURE(isa_name(isa));
    const ForcedIsa forced(isa);
    Rng rng(5);
    const int m = 256, n = 200, k = 1;
    std::vector<float> a(std::size_t(m), 1.0f), b(std::size_t(n), 1.0f), c(std::size_t(m * n));
    std::vector<std::uint64_t> hash(static_cast<std::size_t>(n));
    for (auto& h : hash) h = rng.next();
    KernelEpilogue e;
    e.relu = true;
    e.column_hash = hash.data();
    e.threshold = 0x80000000u;
    e.keep_scale = 2.0f;
    kernel_gemm(m, n, k, a.data(), m, b.data(), 1, 1, c.data(), m, e);
    double kept_units = 0;
    for (float v : c) {
      CHECK((v == 0.0f || v == 2.0f));
      kept_units += v == 2.0f;
    }
    CHECK(std::abs(kept_units / double(m * n) - 0.5) < 0.01);
  }
}

TEST_CASE("the float network's gradient equals the double network's with the same masks") {
  // The float path (micro-kernels where vectorized, else Eigen; the float tanh) against
  // Mlp<double>, whose backprop the central-difference test checks.
  for (Isa isa : supported_isas())
    for (Activation act : {Activation::Relu, Activation::Tanh}) {
      CAPTURE(isa_name(isa));
      CAPTURE(int(act));
      const ForcedIsa forced(isa);
      Rng rng(8);
      const MlpConfig cfg{{7, 256, 128, 64, 7}, act, 0.5};
      const Mlp<float> net(cfg, rng);
      const Mlp<double> ref(cfg, Mlp<double>::Vector(net.params().cast<double>()));
      for (Eigen::Index n : {1, 10, 25}) {
        CAPTURE(n);
        const Mlp<double>::Matrix Xd = Mlp<double>::Matrix::Random(7, n),
                                  Td = Mlp<double>::Matrix::Random(7, n);
        const Eigen::MatrixXf X = Xd.cast<float>(), T = Td.cast<float>();
        const Mlp<double>::Matrix Xr = X.cast<double>(), Tr = T.cast<double>();
        MlpWorkspace<float> ws(net, n);
        MlpWorkspace<double> wsd(ref, n);
        const DropoutKey key{99, 3};
        std::vector<float> g(std::size_t(net.num_params()));
        std::vector<double> gd(g.size());
        const float loss = net.loss_and_gradient(X.data(), T.data(), n, LossKind::Mse, &key,
                                                 nullptr, g.data(), ws);
        const double lossd = ref.loss_and_gradient(Xr.data(), Tr.data(), n, LossKind::Mse, &key,
                                                   nullptr, gd.data(), wsd);
        CHECK(double(loss) == doctest::Approx(lossd).epsilon(1e-5));
        double worst = 0, largest = 0;
        for (std::size_t i = 0; i < g.size(); ++i) {
          worst = std::max(worst, std::abs(double(g[i]) - gd[i]));
          largest = std::max(largest, std::abs(gd[i]));
        }
        CHECK(worst <= 1e-4 * largest);
        // The forward pass without dropout as well.
        Eigen::MatrixXf Y(7, n);
        net.predict(X.data(), n, Y.data(), ws);
        Mlp<double>::Matrix Yd(7, n);
        ref.predict(Xr.data(), n, Yd.data(), wsd);
        CHECK((Y.cast<double>() - Yd).cwiseAbs().maxCoeff() <=
              1e-5 * (1 + Yd.cwiseAbs().maxCoeff()));
      }
    }
}

// Five train steps (forward, backward, Adam) of the thesis's network on 1 or 2 threads.
Mlp<float>::Vector trained_params(int threads) {
  Rng rng(4);
  Mlp<float> net(MlpConfig{}, rng);
  const Eigen::Index n = 25;
  Rng data(9);
  Eigen::MatrixXf X(7, n), T(7, n);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = float(data.uniform(-1, 1));
  for (Eigen::Index i = 0; i < T.size(); ++i) T.data()[i] = float(data.uniform(-1, 1));
  Adam<float> adam(net.num_params());
  MlpWorkspace<float> ws(net, n);
  Mlp<float>::Vector g(net.num_params());
  for (std::uint64_t step = 0; step < 5; ++step) {
    const DropoutKey key{7, step};
    net.train_step(X.data(), T.data(), n, LossKind::L1, &key, nullptr, adam, 1e-3, g.data(), ws,
                   threads);
  }
  return net.params();
}

TEST_CASE("train steps give the same parameter bits on 1 and 2 threads, and on AVX2 and AVX-512") {
  std::vector<Mlp<float>::Vector> vector_variants;
  for (Isa isa : supported_isas()) {
    CAPTURE(isa_name(isa));
    const ForcedIsa forced(isa);
    const Mlp<float>::Vector one = trained_params(1), two = trained_params(2);
    CHECK(one.array().abs().sum() > 0);
    CHECK((one.array() == two.array()).all());
    if (isa != Isa::Generic) vector_variants.push_back(one);
  }
  for (const auto& p : vector_variants) CHECK((p.array() == vector_variants.front().array()).all());
}

TEST_CASE("kernel_transpose equals the element-by-element transpose") {
  for (Isa isa : supported_isas()) {
    CAPTURE(isa_name(isa));
    const ForcedIsa forced(isa);
    Rng rng(6);
    const int shapes[][2] = {{128, 256}, {64, 128}, {7, 64}, {33, 17},
                             {16, 16},   {8, 8},    {9, 15}, {1, 5}};
    for (const auto& s : shapes) {
      const int rows = s[0], cols = s[1];
      CAPTURE(rows);
      CAPTURE(cols);
      const long lds = rows + 2, ldd = cols + 1;
      const std::vector<float> src = random_floats(std::size_t(lds * cols), rng);
      std::vector<float> dst(std::size_t(ldd * rows), -3.0f);
      kernel_transpose(rows, cols, src.data(), lds, dst.data(), ldd);
      int wrong = 0;
      for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c)
          wrong += dst[std::size_t(c + r * ldd)] != src[std::size_t(r + c * lds)];
        wrong += dst[std::size_t(cols + r * ldd)] != -3.0f;  // padding untouched
      }
      CHECK(wrong == 0);
    }
  }
}
