#include "alcal/io/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace alcal {

namespace {

const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                          "#8c564b", "#e377c2", "#7f7f7f", "#17becf", "#bcbd22"};

std::string coordinate(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

// A tick label: few digits, no trailing zeros.
std::string tick_text(double v) {
  char b[32];
  if (std::abs(v) >= 1 && std::abs(v) < 1e7 && v == std::round(v))
    std::snprintf(b, sizeof b, "%.0f", v);
  else
    std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

struct Axis {
  bool log = false;
  double lo = 0, hi = 1;
  double to(double v) const { return log ? std::log10(v) : v; }
  double fraction(double v) const { return (to(v) - to(lo)) / (to(hi) - to(lo)); }
  bool usable(double v) const { return std::isfinite(v) && (!log || v > 0); }
  // About five ticks: powers of ten on a log axis, 1-2-5 steps otherwise.
  std::vector<double> ticks() const {
    std::vector<double> t;
    if (log) {
      for (double e = std::floor(std::log10(lo)); e <= std::ceil(std::log10(hi)); ++e) {
        const double p = std::pow(10.0, e);
        if (p >= lo * (1 - 1e-9) && p <= hi * (1 + 1e-9)) t.push_back(p);
      }
      if (t.size() < 2) t = {lo, hi};
      return t;
    }
    const double raw = (hi - lo) / 5, mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = raw / mag < 1.5   ? mag
                        : raw / mag < 3.5 ? 2 * mag
                        : raw / mag < 7.5 ? 5 * mag
                                          : 10 * mag;
    for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
      t.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
    return t;
  }
};

Axis make_axis(bool log, double lo, double hi) {
  Axis a;
  a.log = log;
  if (!(lo < hi)) {  // one value, or none: a small range around it
    const double c = std::isfinite(lo) ? lo : (log ? 1.0 : 0.0);
    lo = log ? c / 2 : c - 1;
    hi = log ? c * 2 : c + 1;
  }
  if (log) {  // whole decades around the data
    lo = std::pow(10.0, std::floor(std::log10(lo)));
    hi = std::pow(10.0, std::ceil(std::log10(hi)));
  } else {
    const double pad = (hi - lo) * 0.05;
    lo = lo >= 0 && lo - pad < 0 ? 0 : lo - pad;
    hi += pad;
  }
  a.lo = lo;
  a.hi = hi;
  return a;
}

}  // namespace

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

SvgSeries histogram(const std::string& label, const std::vector<double>& values, double lo,
                    double hi, int bins, int color) {
  SvgSeries s;
  s.label = label;
  s.style = SvgSeries::Bars;
  s.color = color;
  const double width = (hi - lo) / bins;
  std::vector<double> count(std::size_t(bins), 0);
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    const int b = std::clamp(int((v - lo) / width), 0, bins - 1);
    count[std::size_t(b)] += 1;
  }
  for (int b = 0; b < bins; ++b) {
    s.x.push_back(lo + (b + 0.5) * width);
    s.y.push_back(count[std::size_t(b)]);
  }
  return s;
}

std::string svg_chart(const SvgChart& c) {
  const double left = 64, right = 16, top = c.title.empty() ? 12 : 30, bottom = 46;
  const double pw = c.width - left - right, ph = c.height - top - bottom;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  Axis probe_x, probe_y;
  probe_x.log = c.log_x;
  probe_y.log = c.log_y;
  bool bars = false;
  for (const SvgSeries& s : c.series) {
    bars |= s.style == SvgSeries::Bars;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double band = i < s.band.size() ? s.band[i] : 0;
      if (!probe_x.usable(s.x[i]) || !probe_y.usable(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, probe_y.usable(s.y[i] - band) ? s.y[i] - band : s.y[i]);
      y_hi = std::max(y_hi, s.y[i] + band);
    }
  }
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(c.width) +
                    "\" height=\"" + std::to_string(c.height) + "\" viewBox=\"0 0 " +
                    std::to_string(c.width) + " " + std::to_string(c.height) +
                    "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">";
  if (!c.title.empty())
    out += "<text x=\"" + coordinate(c.width / 2.0) +
           "\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">" + xml_escape(c.title) + "</text>";
  if (!(x_lo <= x_hi)) {
    out += "<text x=\"" + coordinate(c.width / 2.0) + "\" y=\"" + coordinate(c.height / 2.0) +
           "\" text-anchor=\"middle\">no data</text></svg>";
    return out;
  }
  if (c.fixed_x) {
    x_lo = c.x_min;
    x_hi = c.x_max;
  }
  if (bars && !c.log_y) y_lo = 0;
  Axis ax = make_axis(c.log_x, x_lo, x_hi), ay = make_axis(c.log_y, y_lo, y_hi);
  if (c.fixed_x) {
    ax.lo = c.x_min;
    ax.hi = c.x_max;
  }
  const auto X = [&](double v) { return left + ax.fraction(v) * pw; };
  const auto Y = [&](double v) { return top + (1 - ay.fraction(v)) * ph; };
  // Frame, grid and ticks.
  out += "<rect x=\"" + coordinate(left) + "\" y=\"" + coordinate(top) + "\" width=\"" +
         coordinate(pw) + "\" height=\"" + coordinate(ph) + "\" fill=\"none\" stroke=\"#444\"/>";
  for (double t : ax.ticks()) {
    const double x = X(t);
    out += "<line x1=\"" + coordinate(x) + "\" y1=\"" + coordinate(top) + "\" x2=\"" +
           coordinate(x) + "\" y2=\"" + coordinate(top + ph) + "\" stroke=\"#ddd\"/><text x=\"" +
           coordinate(x) + "\" y=\"" + coordinate(top + ph + 14) + "\" text-anchor=\"middle\">" +
           tick_text(t) + "</text>";
  }
  for (double t : ay.ticks()) {
    const double y = Y(t);
    out += "<line x1=\"" + coordinate(left) + "\" y1=\"" + coordinate(y) + "\" x2=\"" +
           coordinate(left + pw) + "\" y2=\"" + coordinate(y) + "\" stroke=\"#ddd\"/><text x=\"" +
           coordinate(left - 4) + "\" y=\"" + coordinate(y + 4) + "\" text-anchor=\"end\">" +
           tick_text(t) + "</text>";
  }
  out += "<text x=\"" + coordinate(left + pw / 2) + "\" y=\"" + coordinate(c.height - 8.0) +
         "\" text-anchor=\"middle\">" + xml_escape(c.x_label) + "</text>";
  out += "<text transform=\"translate(14," + coordinate(top + ph / 2) +
         ") rotate(-90)\" text-anchor=\"middle\">" + xml_escape(c.y_label) + "</text>";
  // The data, clipped to the plot area.
  out += "<g>";
  int legend = 0;
  for (const SvgSeries& s : c.series) {
    const std::string color = kPalette[std::size_t(s.color) % (sizeof kPalette / sizeof *kPalette)];
    std::vector<std::pair<double, double>> pts, up, down;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!ax.usable(s.x[i]) || !ay.usable(s.y[i])) continue;
      pts.push_back({X(s.x[i]), Y(s.y[i])});
      if (i < s.band.size()) {
        const double lo = ay.usable(s.y[i] - s.band[i]) ? s.y[i] - s.band[i] : ay.lo;
        up.push_back({X(s.x[i]), Y(std::min(s.y[i] + s.band[i], ay.hi))});
        down.push_back({X(s.x[i]), Y(std::max(lo, ay.lo))});
      }
    }
    if (!up.empty()) {
      std::string poly;
      for (const auto& [x, y] : up) poly += coordinate(x) + "," + coordinate(y) + " ";
      for (auto it = down.rbegin(); it != down.rend(); ++it)
        poly += coordinate(it->first) + "," + coordinate(it->second) + " ";
      out += "<polygon points=\"" + poly + "\" fill=\"" + color +
             "\" fill-opacity=\"0.18\" stroke=\"none\"/>";
    }
    if (s.style == SvgSeries::Line && pts.size() > 1) {
      std::string path;
      for (const auto& [x, y] : pts) path += coordinate(x) + "," + coordinate(y) + " ";
      out += "<polyline points=\"" + path + "\" fill=\"none\" stroke=\"" + color +
             "\" stroke-width=\"1.8\"/>";
    }
    if (s.style != SvgSeries::Bars)
      for (const auto& [x, y] : pts)
        out += "<circle cx=\"" + coordinate(x) + "\" cy=\"" + coordinate(y) + "\" r=\"" +
               (s.style == SvgSeries::Points ? "1.8" : "2.5") + "\" fill=\"" + color + "\"" +
               (s.style == SvgSeries::Points ? " fill-opacity=\"0.6\"" : "") + "/>";
    if (s.style == SvgSeries::Bars && pts.size() > 0) {
      const double w = pts.size() > 1 ? (pts[1].first - pts[0].first) * 0.9 : pw / 10;
      for (const auto& [x, y] : pts)
        out += "<rect x=\"" + coordinate(x - w / 2) + "\" y=\"" + coordinate(y) + "\" width=\"" +
               coordinate(w) + "\" height=\"" + coordinate(std::max(0.0, top + ph - y)) +
               "\" fill=\"" + color + "\" fill-opacity=\"0.55\"/>";
    }
    if (!s.label.empty()) {
      const double ly = top + 12 + 14.0 * legend++;
      out += "<rect x=\"" + coordinate(left + pw - 150) + "\" y=\"" + coordinate(ly - 8) +
             "\" width=\"10\" height=\"10\" fill=\"" + color + "\"/><text x=\"" +
             coordinate(left + pw - 136) + "\" y=\"" + coordinate(ly + 1) + "\">" +
             xml_escape(s.label) + "</text>";
    }
  }
  out += "</g></svg>";
  return out;
}

}  // namespace alcal
