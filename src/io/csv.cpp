#include "alcal/io/csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/units.hpp"

namespace alcal {
namespace {

std::string where(const std::string& source, int line, int column = 0) {
  std::string s = source + ":" + std::to_string(line);
  if (column > 0) s += ":" + std::to_string(column);
  return s + ": ";
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view f =
        line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    out.push_back(f);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

CsvTable parse_csv(const std::string& text, const std::string& source) {
  CsvTable t;
  std::vector<double> cells;
  std::size_t pos = 0;
  int line_no = 0;
  bool have_header = false;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;  // blank line
    const auto fields = split_fields(line);
    if (!have_header) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const std::string_view f = fields[i];
        double dummy;
        const auto r = std::from_chars(f.data(), f.data() + f.size(), dummy);
        if (f.empty() || (r.ec == std::errc() && r.ptr == f.data() + f.size()))
          throw FileError(where(source, line_no, int(i) + 1) +
                          "missing header row (expected column names, found '" + std::string(f) +
                          "')");
        t.header.emplace_back(f);
      }
      have_header = true;
      continue;
    }
    if (fields.size() != t.header.size())
      throw FileError(where(source, line_no) + "expected " + std::to_string(t.header.size()) +
                      " columns, found " + std::to_string(fields.size()));
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view f = fields[i];
      double v = 0;
      const char* b = f.data();
      if (!f.empty() && f.front() == '+') ++b;
      const auto r = std::from_chars(b, f.data() + f.size(), v);
      if (f.empty() || r.ec == std::errc::invalid_argument || r.ptr != f.data() + f.size())
        throw FileError(where(source, line_no, int(i) + 1) + "column '" + t.header[i] +
                        "': not a number: '" + std::string(f) + "'");
      if (r.ec == std::errc::result_out_of_range || !std::isfinite(v))
        throw FileError(where(source, line_no, int(i) + 1) + "column '" + t.header[i] +
                        "': not a finite number: '" + std::string(f) + "'");
      cells.push_back(v);
    }
    t.lines.push_back(line_no);
  }
  if (!have_header) throw FileError(source + ": empty file (expected a header row and data)");
  if (t.lines.empty()) throw FileError(source + ": no data rows after the header");
  t.values = Eigen::Map<Eigen::MatrixXd>(cells.data(), Eigen::Index(t.header.size()),
                                         Eigen::Index(t.lines.size()));
  return t;
}

CsvTable read_csv(const std::string& path) { return parse_csv(read_file(path), path); }

std::vector<std::string> config_columns(int dof) {
  std::vector<std::string> c;
  for (int j = 0; j < dof; ++j) c.push_back("q" + std::to_string(j));
  return c;
}

std::vector<std::string> pose_columns() { return {"x", "y", "z", "qw", "qx", "qy", "qz"}; }

Dataset read_dataset(const std::string& path, const DhChain& chain, const ReadOptions& opt) {
  return parse_dataset(read_file(path), path, chain, opt);
}

Dataset parse_dataset(const std::string& text, const std::string& path, const DhChain& chain,
                      const ReadOptions& opt) {
  const CsvTable t = parse_csv(text, path);
  std::vector<std::string> want = config_columns(chain.dof());
  const auto pose = pose_columns();
  const bool has_pose_header = t.header.size() == want.size() + pose.size();
  if (opt.require_labels || has_pose_header) want.insert(want.end(), pose.begin(), pose.end());
  if (opt.require_labels && t.header.size() != want.size())
    throw FileError(where(path, 1) + "a labeled set needs the " + std::to_string(want.size()) +
                    " columns q0..q" + std::to_string(chain.dof() - 1) +
                    ",x,y,z,qw,qx,qy,qz; found " + std::to_string(t.header.size()));
  if (t.header.size() < want.size())
    throw FileError(where(path, 1) + "expected the columns q0..q" +
                    std::to_string(chain.dof() - 1) + " (" + std::to_string(chain.dof()) +
                    " joints of robot '" + chain.name() + "'), found " +
                    std::to_string(t.header.size()) + " columns");
  for (std::size_t i = 0; i < want.size(); ++i)
    if (t.header[i] != want[i])
      throw FileError(where(path, 1, int(i) + 1) + "expected column '" + want[i] + "', found '" +
                      t.header[i] + "'");
  Dataset d;
  const int dof = chain.dof();
  d.Q = t.values.topRows(dof) * kDeg;
  for (Eigen::Index c = 0; c < d.Q.cols(); ++c) {
    for (int j = 0; j < dof; ++j) {
      double& q = d.Q(j, c);
      const double lo = chain.lower()[j], hi = chain.upper()[j];
      // A tolerance of 1e-9 rad absorbs the degree ↔ radian round trip at the limits.
      if (q >= lo - 1e-9 && q <= hi + 1e-9) {
        q = std::min(std::max(q, lo), hi);
        continue;
      }
      if (opt.clamp) {
        q = std::min(std::max(q, lo), hi);
        continue;
      }
      char msg[160];
      std::snprintf(msg, sizeof msg, "column 'q%d': angle %.6g deg outside the limits [%.6g, %.6g]",
                    j, t.values(j, c), lo / kDeg, hi / kDeg);
      throw AngleOutsideLimits(where(path, t.lines[c], j + 1) + msg);
    }
  }
  if (want.size() == std::size_t(dof) + 7) d.Y = t.values.middleRows(dof, 7);
  return d;
}

std::string format_csv(const std::vector<std::string>& header, const Eigen::MatrixXd& values) {
  std::string out;
  for (std::size_t i = 0; i < header.size(); ++i) out += (i ? "," : "") + header[i];
  out += '\n';
  char buf[32];
  for (Eigen::Index c = 0; c < values.cols(); ++c) {
    for (Eigen::Index r = 0; r < values.rows(); ++r) {
      std::snprintf(buf, sizeof buf, "%.17g", values(r, c));
      if (r) out += ',';
      out += buf;
    }
    out += '\n';
  }
  return out;
}

std::string format_dataset(const Dataset& data) {
  std::vector<std::string> header = config_columns(int(data.Q.rows()));
  Eigen::MatrixXd values = data.Q / kDeg;
  if (data.labeled()) {
    const auto p = pose_columns();
    header.insert(header.end(), p.begin(), p.end());
    Eigen::MatrixXd both(values.rows() + 7, values.cols());
    both << values, data.Y;
    values.swap(both);
  }
  return format_csv(header, values);
}

void write_dataset(const std::string& path, const Dataset& data) {
  write_file_atomically(path, format_dataset(data));
}

}  // namespace alcal
