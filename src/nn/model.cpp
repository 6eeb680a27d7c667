#include "alcal/nn/model.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/kinematics/pose.hpp"

namespace alcal {

static_assert(std::endian::native == std::endian::little, "the model file writer assumes a little-endian host");

Eigen::MatrixXf Model::standardize_inputs(const Eigen::MatrixXd& Q) const { return input.apply(Q).cast<float>(); }
Eigen::MatrixXf Model::standardize_outputs(const Eigen::MatrixXd& Y) const { return output.apply(Y).cast<float>(); }

Eigen::MatrixXf Model::predict_standardized(const Eigen::MatrixXf& X, int threads) const {
  const Eigen::Index N = X.cols();
  Eigen::MatrixXf Y(net.output_size(), N);
  constexpr Eigen::Index block = 256;
  const Eigen::Index blocks = (N + block - 1) / block;
  (void)threads;  // unused without OpenMP
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    MlpWorkspace<float> ws(net, block);
#pragma omp for schedule(static)
    for (Eigen::Index b = 0; b < blocks; ++b) {
      const Eigen::Index c0 = b * block, n = std::min(block, N - c0);
      net.predict(X.col(c0).data(), n, Y.col(c0).data(), ws);
    }
  }
  return Y;
}

Eigen::MatrixXd Model::predict_poses(const Eigen::MatrixXd& Q, int threads, bool clip) const {
  if (Q.rows() != input.size())
    throw ConfigError("model expects " + std::to_string(input.size()) + " joint values per configuration, got " +
                      std::to_string(Q.rows()));
  Eigen::MatrixXd P = output.invert(predict_standardized(standardize_inputs(Q), threads).cast<double>());
  if (P.rows() == 7)
    for (Eigen::Index c = 0; c < P.cols(); ++c) normalize_pose_quaternion(P.col(c).data(), clip);
  return P;
}

namespace {

constexpr char kMagic[8] = {'A', 'L', 'C', 'A', 'L', 'M', 'L', 'P'};
constexpr std::uint32_t kVersion = 1;

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

struct Writer {
  std::string out;
  template <class T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.append(b, sizeof(T));
  }
};

struct Reader {
  std::string_view data;
  const std::string& source;
  std::size_t pos = 0;
  [[noreturn]] void fail(const std::string& what) const {
    throw FileError(source + ": " + what + " (byte " + std::to_string(pos) + ")");
  }
  template <class T>
  T get(const char* what) {
    if (data.size() - pos < sizeof(T)) fail(std::string("truncated file: cannot read ") + what);
    T v;
    std::memcpy(&v, data.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  void need(std::uint64_t count, std::size_t each, const char* what) {
    if (count > (data.size() - pos) / each) fail(std::string("truncated file: ") + what + " needs " +
                                                 std::to_string(count * each) + " bytes");
  }
};

void put_standardizer(Writer& w, const Standardizer& s) {
  w.put(std::uint32_t(s.size()));
  for (int i = 0; i < s.size(); ++i) w.put(s.mean[i]);
  for (int i = 0; i < s.size(); ++i) w.put(s.std[i]);
}

Standardizer get_standardizer(Reader& r, std::uint32_t expected, const char* which) {
  const auto d = r.get<std::uint32_t>("standardizer size");
  if (d != expected)
    r.fail(std::string(which) + " standardizer has " + std::to_string(d) + " dimensions, the network " +
           std::to_string(expected));
  r.need(2ULL * d, sizeof(double), "the standardizer");
  Standardizer s;
  s.mean.resize(d);
  s.std.resize(d);
  for (std::uint32_t i = 0; i < d; ++i) s.mean[i] = r.get<double>("mean");
  for (std::uint32_t i = 0; i < d; ++i) s.std[i] = r.get<double>("std");
  if (!s.mean.allFinite() || !(s.std.array() > 0).all() || !s.std.allFinite())
    r.fail(std::string(which) + " standardizer has a non-finite mean or a std that is not > 0");
  return s;
}

}  // namespace

std::string serialize_model(const Model& m) {
  Writer w;
  w.out.append(kMagic, 8);
  w.put(kVersion);
  const auto& sizes = m.net.config().sizes;
  w.put(std::uint32_t(sizes.size()));
  for (int s : sizes) w.put(std::uint32_t(s));
  w.put(std::uint8_t(m.net.config().activation));
  for (int i = 0; i < 3; ++i) w.put(std::uint8_t(0));
  w.put(m.net.config().dropout);
  w.put(std::uint64_t(m.net.num_params()));
  for (Eigen::Index i = 0; i < m.net.num_params(); ++i) w.put(m.net.params()[i]);
  put_standardizer(w, m.input);
  put_standardizer(w, m.output);
  w.put(fnv1a(w.out));
  return w.out;
}

Model deserialize_model(std::string_view bytes, const std::string& source) {
  Reader r{bytes, source};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    r.fail("not an alcal model file (wrong magic)");
  r.pos = 8;
  const auto version = r.get<std::uint32_t>("version");
  if (version != kVersion)
    r.fail("unknown model file version " + std::to_string(version) + " (this alcal reads version 1)");
  const auto count = r.get<std::uint32_t>("layer count");
  if (count < 2 || count > 64) r.fail("layer count " + std::to_string(count) + " is not in [2, 64]");
  MlpConfig cfg;
  cfg.sizes.clear();
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto s = r.get<std::uint32_t>("layer size");
    if (s < 1 || s > 65536) r.fail("layer size " + std::to_string(s) + " is not in [1, 65536]");
    cfg.sizes.push_back(int(s));
  }
  const auto act = r.get<std::uint8_t>("activation");
  if (act > 1) r.fail("unknown activation " + std::to_string(act));
  cfg.activation = Activation(act);
  for (int i = 0; i < 3; ++i) r.get<std::uint8_t>("padding");
  cfg.dropout = r.get<double>("dropout");
  if (!(cfg.dropout >= 0 && cfg.dropout < 1)) r.fail("dropout " + std::to_string(cfg.dropout) + " is not in [0, 1)");
  const auto n = r.get<std::uint64_t>("parameter count");
  if (n != std::uint64_t(Mlp<float>::num_params(cfg.sizes)))
    r.fail("parameter count " + std::to_string(n) + " does not match the layer sizes (" +
           std::to_string(Mlp<float>::num_params(cfg.sizes)) + ")");
  r.need(n, sizeof(float), "the parameters");
  Mlp<float>::Vector params(static_cast<Eigen::Index>(n));
  for (std::uint64_t i = 0; i < n; ++i) params[Eigen::Index(i)] = r.get<float>("parameter");
  if (!params.allFinite()) r.fail("non-finite network parameter");
  Standardizer in = get_standardizer(r, std::uint32_t(cfg.sizes.front()), "input");
  Standardizer out = get_standardizer(r, std::uint32_t(cfg.sizes.back()), "output");
  const std::size_t body = r.pos;
  const auto hash = r.get<std::uint64_t>("checksum");
  if (hash != fnv1a(bytes.substr(0, body))) r.fail("checksum mismatch: the file is corrupt");
  if (r.pos != bytes.size()) r.fail("unexpected bytes after the end of the model");
  return Model{Mlp<float>(cfg, std::move(params)), std::move(in), std::move(out)};
}

void save_model(const std::string& path, const Model& m) { write_file_atomically(path, serialize_model(m)); }

Model load_model(const std::string& path) { return deserialize_model(read_file(path), path); }

}  // namespace alcal
