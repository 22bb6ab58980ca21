#pragma once
// An energy-over-time plot as a self-contained SVG file, the figure of the OpenGM benchmark papers: one line per
// solver, its energy (solid) and lower bound (dashed) against wall time on a logarithmic axis.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace gmopt_tools {

struct TracePoint {
  double time_s = 0;
  double energy = NAN;  ///< NaN: no labelling at this point
  double bound = NAN;   ///< NaN: no bound at this point
};

struct Trace {
  std::string solver;
  std::vector<TracePoint> points;
};

namespace detail {

inline std::string number(double x, const char* format = "%.1f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

inline std::string escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

/// The final energy of a trace (NaN if it has none).
inline double final_energy(const Trace& t) {
  for (auto it = t.points.rbegin(); it != t.points.rend(); ++it)
    if (std::isfinite(it->energy)) return it->energy;
  return NAN;
}

/// The y range: from the lowest energy or bound up to the highest final energy that is not far off the others
/// (at most 50 times the median's distance from the bottom: one poor solver, ICM beside TRW-S, would otherwise
/// flatten every other line), plus as much again so that each solver's approach shows. What lies above is drawn at
/// the top edge and its legend entry says so; bounds below the best one's level are cut at the bottom edge.
inline std::pair<double, double> energy_range(const std::vector<Trace>& traces) {
  double lo = INFINITY, best_bound = -INFINITY;
  std::vector<double> finals;
  for (const Trace& t : traces) {
    for (const TracePoint& p : t.points) {
      if (std::isfinite(p.energy)) lo = std::min(lo, p.energy);
      if (std::isfinite(p.bound)) best_bound = std::max(best_bound, p.bound);
    }
    if (std::isfinite(final_energy(t))) finals.push_back(final_energy(t));
  }
  if (!std::isfinite(lo) || finals.empty()) return {0, 1};
  lo = std::min(lo, best_bound);  // the best bound shows; the first iterations' bounds may lie below the axis
  std::sort(finals.begin(), finals.end());
  const double median_excess = finals[(finals.size() - 1) / 2] - lo;
  double hi = finals.front();
  for (double f : finals)
    if (f - lo <= 50 * median_excess) hi = std::max(hi, f);
  const double span = hi - lo > 0 ? hi - lo : std::max(1e-9, 1e-6 * std::abs(hi));
  return {lo - 0.05 * span, hi + span};
}

}  // namespace detail

/// The plot of `traces` as SVG text; points with a time <= 0 are drawn at the axis's left end.
inline std::string energy_plot_svg(const std::string& title, const std::vector<Trace>& traces) {
  const double W = 760, H = 440, left = 110, right = 170, top = 40, bottom = 50;
  const double pw = W - left - right, ph = H - top - bottom;
  double t_min = INFINITY, t_max = 0;
  for (const Trace& t : traces)
    for (const TracePoint& p : t.points)
      if (p.time_s > 0) {
        t_min = std::min(t_min, p.time_s);
        t_max = std::max(t_max, p.time_s);
      }
  if (!std::isfinite(t_min)) t_min = t_max = 1e-3;
  double lt0 = std::floor(std::log10(t_min)), lt1 = std::ceil(std::log10(t_max));
  if (lt1 <= lt0) lt1 = lt0 + 1;
  const std::pair<double, double> range = detail::energy_range(traces);
  const double e0 = range.first, e1 = range.second;  // not a binding: clang before 16 cannot capture one
  auto X = [&](double t) { return left + pw * (std::log10(std::max(t, std::pow(10.0, lt0))) - lt0) / (lt1 - lt0); };
  auto Y = [&](double e) { return top + ph * (1.0 - std::clamp((e - e0) / (e1 - e0), 0.0, 1.0)); };
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                  "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};

  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + detail::number(W, "%.0f") + "\" height=\"" +
                  detail::number(H, "%.0f") + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + detail::number(left) + "\" y=\"22\" font-size=\"14\">" + detail::escaped(title) + "</text>\n";
  s += "<rect x=\"" + detail::number(left) + "\" y=\"" + detail::number(top) + "\" width=\"" + detail::number(pw) +
       "\" height=\"" + detail::number(ph) + "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double lt = lt0; lt <= lt1 + 1e-9; lt += 1) {  // decades on the time axis
    const double x = X(std::pow(10.0, lt));
    s += "<line x1=\"" + detail::number(x) + "\" y1=\"" + detail::number(top) + "\" x2=\"" + detail::number(x) +
         "\" y2=\"" + detail::number(top + ph) + "\" stroke=\"#ddd\"/>\n";
    s += "<text x=\"" + detail::number(x) + "\" y=\"" + detail::number(top + ph + 16) + "\" text-anchor=\"middle\">" +
         detail::number(std::pow(10.0, lt), "%g") + "</text>\n";
  }
  for (int k = 0; k <= 4; ++k) {  // five energy ticks
    const double e = e0 + (e1 - e0) * k / 4.0, y = Y(e);
    s += "<line x1=\"" + detail::number(left) + "\" y1=\"" + detail::number(y) + "\" x2=\"" + detail::number(left + pw) +
         "\" y2=\"" + detail::number(y) + "\" stroke=\"#eee\"/>\n";
    s += "<text x=\"" + detail::number(left - 6) + "\" y=\"" + detail::number(y + 4) + "\" text-anchor=\"end\">" +
         detail::number(e, "%.8g") + "</text>\n";
  }
  s += "<text x=\"" + detail::number(left + pw / 2) + "\" y=\"" + detail::number(H - 10) +
       "\" text-anchor=\"middle\">time [s]</text>\n";
  s += "<text x=\"16\" y=\"" + detail::number(top + ph / 2) + "\" transform=\"rotate(-90 16 " +
       detail::number(top + ph / 2) + ")\" text-anchor=\"middle\">energy (solid), lower bound (dashed)</text>\n";

  for (std::size_t k = 0; k < traces.size(); ++k) {
    const std::string colour = colours[k % (sizeof colours / sizeof *colours)];
    std::string energy, bound;
    for (const TracePoint& p : traces[k].points) {
      // Energy as a step line: a labelling holds until the next one is found.
      if (std::isfinite(p.energy)) {
        if (!energy.empty()) energy += detail::number(X(p.time_s)) + "," + energy.substr(energy.rfind(',') + 1) + " ";
        energy += detail::number(X(p.time_s)) + "," + detail::number(Y(p.energy)) + " ";
      }
      if (std::isfinite(p.bound)) bound += detail::number(X(p.time_s)) + "," + detail::number(Y(p.bound)) + " ";
    }
    if (!energy.empty())
      s += "<polyline class=\"energy\" fill=\"none\" stroke=\"" + colour + "\" stroke-width=\"2\" points=\"" + energy + "\"/>\n";
    // The result as reported: a dot, so that a solver with one point (ICM, QPBO) shows too.
    for (auto it = traces[k].points.rbegin(); it != traces[k].points.rend(); ++it)
      if (std::isfinite(it->energy)) {
        s += "<circle class=\"result\" cx=\"" + detail::number(X(it->time_s)) + "\" cy=\"" + detail::number(Y(it->energy)) +
             "\" r=\"4\" fill=\"" + colour + "\"/>\n";
        break;
      }
    if (!bound.empty())
      s += "<polyline class=\"bound\" fill=\"none\" stroke=\"" + colour + "\" stroke-width=\"1.5\" stroke-dasharray=\"5,3\" points=\"" +
           bound + "\"/>\n";
    const double ly = top + 14 + 18.0 * static_cast<double>(k);
    s += "<line x1=\"" + detail::number(left + pw + 12) + "\" y1=\"" + detail::number(ly - 4) + "\" x2=\"" +
         detail::number(left + pw + 36) + "\" y2=\"" + detail::number(ly - 4) + "\" stroke=\"" + colour +
         "\" stroke-width=\"2\"/>\n";
    const double last = detail::final_energy(traces[k]);
    const bool above = std::isfinite(last) && last > e1;
    s += "<text x=\"" + detail::number(left + pw + 42) + "\" y=\"" + detail::number(ly) + "\">" +
         detail::escaped(traces[k].solver) + (above ? " (above)" : "") + "</text>\n";
  }
  s += "</svg>\n";
  return s;
}

inline void write_energy_plot(const std::string& path, const std::string& title, const std::vector<Trace>& traces) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << energy_plot_svg(title, traces);
  if (!out) throw std::runtime_error(path + ": write error");
}

}  // namespace gmopt_tools
