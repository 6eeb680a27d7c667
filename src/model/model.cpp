#include "alcal/model/model.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/kinematics/joint_errors.hpp"
#include "alcal/kinematics/pose.hpp"

namespace alcal {

Eigen::MatrixXd Model::input_features(const Eigen::MatrixXd& Q) const {
  if (features == InputFeatures::Angles) return Q;
  Eigen::MatrixXd F(2 * Q.rows(), Q.cols());
  F << Q.array().sin().matrix(), Q.array().cos().matrix();
  return F;
}

void Model::standardized_input(const double* q, float* out) const {
  const int n = joints();
  for (int j = 0; j < n; ++j) {
    if (features == InputFeatures::Angles) {
      out[j] = float((q[j] - input.mean[j]) / input.std[j]);
    } else {
      out[j] = float((std::sin(q[j]) - input.mean[j]) / input.std[j]);
      out[n + j] = float((std::cos(q[j]) - input.mean[n + j]) / input.std[n + j]);
    }
  }
}

Eigen::MatrixXf Model::standardize_inputs(const Eigen::MatrixXd& Q) const {
  return input.apply(input_features(Q)).cast<float>();
}
Eigen::MatrixXf Model::standardize_outputs(const Eigen::MatrixXd& Y) const {
  return output.apply(Y).cast<float>();
}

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

namespace {
void check_configurations(const Model& m, const Eigen::MatrixXd& Q) {
  if (Q.rows() != m.joints())
    throw ConfigError("model expects " + std::to_string(m.joints()) +
                      " joint values per configuration, got " + std::to_string(Q.rows()));
}

// The correction (dt, dq) that takes pose `base` to `measured`.
Vector7d correction(const Pose& base, const Pose& measured) {
  Vector7d d;
  d.head<3>() = measured.t - base.t;
  d.tail<4>() = quaternion_from_rotation(base.R.transpose() * measured.R);
  return d;
}
}  // namespace

Eigen::MatrixXd Model::network_targets(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y) const {
  if (!base) return Y;
  check_configurations(*this, Q);
  Eigen::MatrixXd D(7, Y.cols());
  for (Eigen::Index c = 0; c < Y.cols(); ++c) {
    Pose measured;
    measured.t = Y.col(c).head<3>();
    measured.R = rotation_from_quaternion(Y.col(c).tail<4>());
    D.col(c) = correction(base->forward(Q.col(c).data()), measured);
  }
  return D;
}

Eigen::MatrixXf Model::standardize_labels(const Eigen::MatrixXd& Q,
                                          const Eigen::MatrixXd& Y) const {
  return output.apply(network_targets(Q, Y)).cast<float>();
}

Eigen::VectorXd Model::standardized_label(const double* q, const Vector7d& pose) const {
  const Eigen::MatrixXd Q = Eigen::Map<const Eigen::VectorXd>(q, joints());
  return output.apply(network_targets(Q, pose)).col(0);
}

PoseWorkspace::PoseWorkspace(const Model& m, Eigen::Index capacity)
    : net_(m.net, capacity),
      inputs_(m.net.input_size(), capacity),
      outputs_(m.net.output_size(), capacity) {}

void Model::predict_poses(const double* Q, Eigen::Index n, double* P, PoseWorkspace& ws,
                          bool clip) const {
  ALCAL_ASSERT(n <= ws.capacity());
  const Eigen::Index outputs = net.output_size();
  for (Eigen::Index c = 0; c < n; ++c)
    standardized_input(Q + c * joints(), ws.inputs_.col(c).data());
  net.predict(ws.inputs_.data(), n, ws.outputs_.data(), ws.net_);
  for (Eigen::Index c = 0; c < n; ++c) {
    double* p = P + c * outputs;
    for (Eigen::Index i = 0; i < outputs; ++i)
      p[i] = double(ws.outputs_(i, c)) * output.std[i] + output.mean[i];
    if (base) {
      const Pose b = base->forward(Q + c * joints());
      const Eigen::Map<const Eigen::Vector4d> dq(p + 3);
      Pose pose;
      pose.t = b.t + Eigen::Map<const Eigen::Vector3d>(p);
      pose.R = b.R * rotation_from_quaternion(dq.normalized());
      Eigen::Map<Vector7d>{p} = pose_vector(pose);
    } else if (outputs == 7) {
      normalize_pose_quaternion(p, clip);
    }
  }
}

Eigen::MatrixXd Model::predict_poses(const Eigen::MatrixXd& Q, int threads, bool clip) const {
  check_configurations(*this, Q);
  const Eigen::Index N = Q.cols();
  Eigen::MatrixXd P(net.output_size(), N);
  constexpr Eigen::Index block = 256;
  const Eigen::Index blocks = (N + block - 1) / block;
  (void)threads;  // unused without OpenMP
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    PoseWorkspace ws(*this, std::min(block, N));
#pragma omp for schedule(static)
    for (Eigen::Index b = 0; b < blocks; ++b) {
      const Eigen::Index c0 = b * block, n = std::min(block, N - c0);
      predict_poses(Q.col(c0).data(), n, P.col(c0).data(), ws, clip);
    }
  }
  return P;
}

Model hybrid_model(MlpConfig config, const Eigen::MatrixXd& Q, DhChain base, Rng& rng) {
  if (config.sizes.size() < 2 || config.sizes.back() != 7)
    throw ConfigError("hybrid_model: the network must have 7 outputs");
  if (Q.rows() != base.dof())
    throw ConfigError("hybrid_model: configurations and base robot differ in joints");
  config.sizes.front() = 2 * base.dof();
  Mlp<float> net(config, rng);
  const int last = net.num_layers() - 1;
  auto& p = net.params();
  p.segment(net.W(last).data() - p.data(), net.W(last).size()).setZero();
  p.segment(net.b(last).data() - p.data(), net.b(last).size()).setZero();
  Eigen::MatrixXd identity = Eigen::MatrixXd::Zero(7, 1);
  identity(3, 0) = 1;
  Model m{std::move(net),
          {},
          correction_standardizer(identity),
          std::move(base),
          InputFeatures::SinCos};
  m.input = Standardizer::fit(m.input_features(Q));
  return m;
}

Standardizer correction_standardizer(const Eigen::MatrixXd& D) {
  if (D.rows() != 7 || D.cols() < 1)
    throw ConfigError("correction_standardizer: needs 7 × N corrections, N >= 1");
  const double n = double(D.cols());
  const double position = std::max(1e-3, std::sqrt(D.topRows(3).squaredNorm() / (3 * n)));  // [mm]
  const double rotation = std::max(1e-6, std::sqrt(D.middleRows(4, 3).squaredNorm() / (3 * n)));
  Standardizer s;
  s.mean = Eigen::VectorXd::Zero(7);
  s.mean[3] = 1;
  s.std.resize(7);
  s.std << position, position, position, 1, rotation, rotation, rotation;
  return s;
}

namespace {

constexpr char kMagic[8] = {'A', 'L', 'C', 'A', 'L', 'M', 'L', 'P'};
constexpr std::uint32_t kVersion = 2;
// Version 3: each base link also carries its shape (a URDF joint's origin and axis); written
// only when the base has such links, so DH models keep their version-2 bytes.
constexpr std::uint32_t kOriginVersion = 3;
// Version 4: after the base (with shapes, as version 3) its gravity, every link's load and
// its joint errors; written only when the base has joint errors (loads alone change no
// prediction, and the older versions keep their bytes).
constexpr std::uint32_t kJointErrorVersion = 4;
// Version 5: after the payload, the harmonics of the motors' angles and the gear ratios;
// written only when there are such harmonics.
constexpr std::uint32_t kGearVersion = 5;

bool needs_joint_error_version(const DhChain& c) { return c.joint_errors() != nullptr; }
bool needs_gear_version(const DhChain& c) {
  return c.joint_errors() && c.joint_errors()->shape.gear_harmonics > 0;
}

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

// The unsigned integer of T's size: values are written byte by byte, least significant
// first, so that files are little-endian on every host.
template <class T>
using Bits = std::conditional_t<sizeof(T) == 1, std::uint8_t,
                                std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;

struct Writer {
  std::string out;
  template <class T>
  void put(T v) {
    static_assert(sizeof(T) == 1 || sizeof(T) == 4 || sizeof(T) == 8);
    auto bits = std::bit_cast<Bits<T>>(v);
    for (std::size_t i = 0; i < sizeof(T); ++i, bits = Bits<T>(bits >> 8)) out += char(bits & 0xff);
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
    Bits<T> bits = 0;
    for (std::size_t i = sizeof(T); i-- > 0;)
      bits = Bits<T>((bits << 8) | Bits<T>(static_cast<unsigned char>(data[pos + i])));
    pos += sizeof(T);
    return std::bit_cast<T>(bits);
  }
  void need(std::uint64_t count, std::size_t each, const char* what) {
    if (count > (data.size() - pos) / each)
      fail(std::string("truncated file: ") + what + " needs " + std::to_string(count * each) +
           " bytes");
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
    r.fail(std::string(which) + " standardizer has " + std::to_string(d) +
           " dimensions, the network " + std::to_string(expected));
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

void put_chain(Writer& w, const DhChain& c) {
  const bool extended = needs_joint_error_version(c);
  w.put(std::uint32_t(c.name().size()));
  w.out += c.name();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) w.put(c.base().R(r, k));
  for (int r = 0; r < 3; ++r) w.put(c.base().t[r]);
  w.put(std::uint32_t(c.num_links()));
  for (const DhLink& l : c.links()) {
    w.put(l.a), w.put(l.d), w.put(l.alpha), w.put(l.offset);
    w.put(std::uint8_t(l.fixed));
    w.put(l.fixed_value), w.put(l.min), w.put(l.max);
    if (c.all_dh() && !extended) continue;
    w.put(std::uint8_t(l.shape == LinkShape::Origin)), w.put(std::uint8_t(l.prismatic));
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) w.put(l.origin.R(i, k));
    for (int i = 0; i < 3; ++i) w.put(l.origin.t[i]);
    for (int i = 0; i < 3; ++i) w.put(l.axis[i]);
  }
  if (!extended) return;
  for (int i = 0; i < 3; ++i) w.put(c.gravity()[i]);
  for (const DhLink& l : c.links()) {
    w.put(l.mass_kg);
    for (int i = 0; i < 3; ++i) w.put(l.moment_kg_mm[i]);
  }
  const JointErrors* e = c.joint_errors();
  w.put(std::uint8_t(e ? 1 : 0));
  if (!e) return;
  w.put(std::uint8_t(e->shape.compliance)), w.put(std::uint32_t(e->shape.harmonics));
  w.put(e->shape.payload_kg);
  for (int i = 0; i < 3; ++i) w.put(e->shape.payload_com_mm[i]);
  if (e->shape.gear_harmonics > 0) {
    w.put(std::uint32_t(e->shape.gear_harmonics));
    w.put(std::uint32_t(e->shape.gear_ratios.size()));
    for (double n : e->shape.gear_ratios) w.put(n);
  }
  w.put(std::uint32_t(e->values.size()));
  for (Eigen::Index p = 0; p < e->values.size(); ++p) w.put(e->values[p]);
}

DhChain get_chain(Reader& r, bool shapes, bool extended, bool gears) {
  const auto name_size = r.get<std::uint32_t>("base robot name size");
  r.need(name_size, 1, "the base robot name");
  std::string name(r.data.substr(r.pos, name_size));
  r.pos += name_size;
  auto finite = [&](const char* what) {
    const double v = r.get<double>(what);
    if (!std::isfinite(v)) r.fail(std::string("base robot: non-finite ") + what);
    return v;
  };
  Pose base;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) base.R(i, k) = finite("base rotation");
  for (int i = 0; i < 3; ++i) base.t[i] = finite("base translation");
  if (!(base.R.transpose() * base.R).isIdentity(1e-9))
    r.fail("base robot: the base rotation is not orthonormal");
  const auto count = r.get<std::uint32_t>("base robot link count");
  if (count < 1 || count > 1024)
    r.fail("base robot: link count " + std::to_string(count) + " is not in [1, 1024]");
  std::vector<DhLink> links(count);
  for (DhLink& l : links) {
    l.a = finite("a"), l.d = finite("d"), l.alpha = finite("alpha"), l.offset = finite("offset");
    const auto fixed = r.get<std::uint8_t>("fixed flag");
    if (fixed > 1) r.fail("base robot: fixed flag " + std::to_string(fixed) + " is not 0 or 1");
    l.fixed = fixed == 1;
    l.fixed_value = finite("fixed value"), l.min = finite("min"), l.max = finite("max");
    if (!shapes) continue;
    const auto origin = r.get<std::uint8_t>("link shape");
    const auto prismatic = r.get<std::uint8_t>("prismatic flag");
    if (origin > 1 || prismatic > 1) r.fail("base robot: a link's shape flags are not 0 or 1");
    l.shape = origin ? LinkShape::Origin : LinkShape::Dh;
    l.prismatic = prismatic == 1;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) l.origin.R(i, k) = finite("origin rotation");
    for (int i = 0; i < 3; ++i) l.origin.t[i] = finite("origin translation");
    for (int i = 0; i < 3; ++i) l.axis[i] = finite("axis");
    if (!(l.origin.R.transpose() * l.origin.R).isIdentity(1e-9))
      r.fail("base robot: a link's origin rotation is not orthonormal");
    if (l.shape == LinkShape::Origin && !(l.axis.norm() > 0))
      r.fail("base robot: a link's joint axis is zero");
  }
  if (!extended) try {
      return DhChain(std::move(links), base, name);
    } catch (const ConfigError& e) {
      r.fail(std::string("base robot: ") + e.what());
    }
  Eigen::Vector3d gravity;
  for (int i = 0; i < 3; ++i) gravity[i] = finite("gravity");
  for (DhLink& l : links) {
    l.mass_kg = finite("link mass");
    for (int i = 0; i < 3; ++i) l.moment_kg_mm[i] = finite("link mass moment");
  }
  const auto has_errors = r.get<std::uint8_t>("joint error flag");
  if (has_errors > 1) r.fail("base robot: joint error flag " + std::to_string(has_errors));
  JointErrorShape shape;
  Eigen::VectorXd values;
  if (has_errors) {
    const auto form = r.get<std::uint8_t>("compliance form");
    if (form > std::uint8_t(ComplianceForm::Joints))
      r.fail("base robot: unknown compliance form " + std::to_string(form));
    shape.compliance = ComplianceForm(form);
    shape.harmonics = int(r.get<std::uint32_t>("harmonics"));
    shape.payload_kg = finite("payload mass");
    for (int i = 0; i < 3; ++i) shape.payload_com_mm[i] = finite("payload centre of mass");
    if (gears) {
      shape.gear_harmonics = int(r.get<std::uint32_t>("gear harmonics"));
      const auto ratios = r.get<std::uint32_t>("gear ratio count");
      r.need(ratios, sizeof(double), "the gear ratios");
      shape.gear_ratios.resize(ratios);
      for (double& n : shape.gear_ratios) n = finite("gear ratio");
    }
    const auto n = r.get<std::uint32_t>("joint error count");
    r.need(n, sizeof(double), "the joint errors");
    values.resize(n);
    for (std::uint32_t p = 0; p < n; ++p) values[p] = finite("joint error value");
  }
  try {
    DhChain chain = DhChain(std::move(links), base, name).with_gravity(gravity);
    if (!has_errors) return chain;
    shape.validate();
    auto e = std::make_shared<JointErrors>(zero_joint_errors(chain, shape));
    if (e->values.size() != values.size())
      r.fail("base robot: " + std::to_string(values.size()) + " joint error values for " +
             std::to_string(e->values.size()) + " terms");
    e->values = values;
    return chain.with_joint_errors(std::move(e));
  } catch (const ConfigError& e) {
    r.fail(std::string("base robot: ") + e.what());
  }
}

}  // namespace

std::string serialize_model(const Model& m) {
  Writer w;
  w.out.append(kMagic, 8);
  w.put(m.base && needs_gear_version(*m.base)          ? kGearVersion
        : m.base && needs_joint_error_version(*m.base) ? kJointErrorVersion
        : m.base && !m.base->all_dh()                  ? kOriginVersion
                                                       : kVersion);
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
  w.put(std::uint8_t((m.base.has_value() ? 1 : 0) | (m.features == InputFeatures::SinCos ? 2 : 0)));
  if (m.base) put_chain(w, *m.base);
  w.put(fnv1a(w.out));
  return w.out;
}

Model deserialize_model(std::string_view bytes, const std::string& source) {
  Reader r{bytes, source};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    r.fail("not an alcal model file (wrong magic)");
  r.pos = 8;
  const auto version = r.get<std::uint32_t>("version");
  const auto known = [](std::uint32_t v) { return v >= 1 && v <= kGearVersion; };
  if (!known(version) && known(__builtin_bswap32(version)))
    r.fail(
        "the file is big-endian (version " + std::to_string(__builtin_bswap32(version)) +
        " written in the other byte order); alcal model files are little-endian on every machine");
  if (!known(version))
    r.fail("unknown model file version " + std::to_string(version) +
           " (this alcal reads versions 1 to 5)");
  const auto count = r.get<std::uint32_t>("layer count");
  if (count < 2 || count > 64)
    r.fail("layer count " + std::to_string(count) + " is not in [2, 64]");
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
  if (!(cfg.dropout >= 0 && cfg.dropout < 1))
    r.fail("dropout " + std::to_string(cfg.dropout) + " is not in [0, 1)");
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
  std::optional<DhChain> base;
  InputFeatures features = InputFeatures::Angles;
  if (version >= 2) {
    const auto flags = r.get<std::uint8_t>("flags");
    if (flags > 3) r.fail("unknown flags " + std::to_string(flags));
    if (flags & 2) {
      features = InputFeatures::SinCos;
      if (cfg.sizes.front() % 2)
        r.fail("sin/cos features need an even input size, not " +
               std::to_string(cfg.sizes.front()));
    }
    if (flags & 1) {
      base = get_chain(r, version >= kOriginVersion, version >= kJointErrorVersion,
                       version >= kGearVersion);
      const int inputs = base->dof() * (features == InputFeatures::SinCos ? 2 : 1);
      if (inputs != cfg.sizes.front() || cfg.sizes.back() != 7)
        r.fail("the base robot has " + std::to_string(base->dof()) + " joints; the network takes " +
               std::to_string(cfg.sizes.front()) + " inputs and must give 7 outputs");
    }
  }
  const std::size_t body = r.pos;
  const auto hash = r.get<std::uint64_t>("checksum");
  if (hash != fnv1a(bytes.substr(0, body))) r.fail("checksum mismatch: the file is corrupt");
  if (r.pos != bytes.size()) r.fail("unexpected bytes after the end of the model");
  return Model{Mlp<float>(cfg, std::move(params)), std::move(in), std::move(out), std::move(base),
               features};
}

void save_model(const std::string& path, const Model& m) {
  write_file_atomically(path, serialize_model(m));
}

Model load_model(const std::string& path) { return deserialize_model(read_file(path), path); }

}  // namespace alcal
