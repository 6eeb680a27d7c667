#pragma once
// Small inline-SVG charts for the HTML report and the figures in docs/: axes (linear or
// log), lines with ±bands, points, histograms, a legend. Self-contained text (no script,
// no external font): a browser shows it offline and prints it.
#include <string>
#include <vector>

namespace alcal {

struct SvgSeries {
  std::string label;
  std::vector<double> x, y;
  std::vector<double> band;  // ± around y (empty: none)
  enum Style { Line, Points, Bars } style = Line;
  int color = 0;  // index into the palette
};

struct SvgChart {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  int width = 560, height = 320;
  std::vector<SvgSeries> series;
  // Optional fixed x range (both NaN: from the data).
  double x_min = 0, x_max = 0;
  bool fixed_x = false;
};

// The chart as an <svg> element. Non-finite values (and non-positive ones on a log axis)
// are left out; a chart with nothing to draw says so.
std::string svg_chart(const SvgChart& chart);

// Histogram series: `bins` bars over [lo, hi] of `values`, counts as y.
SvgSeries histogram(const std::string& label, const std::vector<double>& values, double lo,
                    double hi, int bins, int color);

// XML/HTML text escaped for element content and attribute values.
std::string xml_escape(const std::string& text);

}  // namespace alcal
