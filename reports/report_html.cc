#include "reports/report_html.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.h"

namespace lt3d::reports {

namespace {

// A colour-blind-safe palette (Okabe-Ito), cycled.
const char* Colour(size_t i) {
  static const char* palette[] = {"#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000"};
  return palette[i % 8];
}

std::string Esc(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

struct Frame {
  double left = 60, right = 220, top = 30, bottom = 45, width = 720, height = 360;
  double x0, x1, y0, y1;
  double X(double x) const { return left + (x - x0) / (x1 - x0) * (width - left - right); }
  double Y(double y) const { return height - bottom - (y - y0) / (y1 - y0) * (height - top - bottom); }
};

std::string Axes(const Frame& f, const std::string& title, const std::string& x_label, const std::string& y_label) {
  std::string out = fmt::format("<text x=\"{}\" y=\"18\" font-size=\"14\" font-weight=\"bold\">{}</text>\n", f.left, Esc(title));
  out += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#333\"/>\n", f.left, f.height - f.bottom,
                     f.width - f.right);
  out += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#333\"/>\n", f.left, f.top, f.height - f.bottom);
  for (int k = 0; k <= 4; ++k) {
    const double y = f.y0 + (f.y1 - f.y0) * k / 4;
    out += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"end\">{:.2g}</text>\n", f.left - 6, f.Y(y) + 4, y);
    out += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#ddd\"/>\n", f.left, f.Y(y), f.width - f.right);
  }
  out += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\">{}</text>\n",
                     (f.left + f.width - f.right) / 2, f.height - 8, Esc(x_label));
  out += fmt::format("<text x=\"14\" y=\"{0}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 14 {0})\">{1}</text>\n",
                     (f.top + f.height - f.bottom) / 2, Esc(y_label));
  return out;
}

}  // namespace

std::string SvgLinePlot(const std::string& id, const std::string& title, const std::string& x_label,
                        const std::string& y_label, const std::vector<double>& x, const std::vector<LineSeries>& series,
                        double y_min, double y_max) {
  Frame f;
  f.x0 = x.empty() ? 0 : x.front();
  f.x1 = x.size() < 2 ? f.x0 + 1 : x.back();
  f.y0 = y_min;
  f.y1 = y_max;
  std::string out = fmt::format("<svg class=\"plot\" id=\"{}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\">\n",
                                id, f.width, f.height);
  out += Axes(f, title, x_label, y_label);
  for (double xv : x) {
    out += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">{:g}</text>\n", f.X(xv),
                       f.height - f.bottom + 15, xv);
  }
  for (size_t s = 0; s < series.size(); ++s) {
    std::string points;
    for (size_t i = 0; i < x.size() && i < series[s].y.size(); ++i) {
      const double y = series[s].y[i];
      if (!std::isfinite(y)) continue;
      points += fmt::format("{:.1f},{:.1f} ", f.X(x[i]), f.Y(std::clamp(y, y_min, y_max)));
      out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n", f.X(x[i]),
                         f.Y(std::clamp(y, y_min, y_max)), Colour(s));
    }
    // Past the palette's 8 colours, lines are dashed so no two series look alike.
    out += fmt::format("<polyline class=\"series\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\"{} points=\"{}\"><title>{}</title></polyline>\n",
                       Colour(s), s >= 8 ? " stroke-dasharray=\"6 3\"" : "", points, Esc(series[s].name));
    out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>", f.width - f.right + 12,
                       f.top + 18 * s, Colour(s));
    out += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"11\">{}</text>\n", f.width - f.right + 30, f.top + 18 * s + 10,
                       Esc(series[s].name));
  }
  return out + "</svg>\n";
}

std::string SvgStripPlot(const std::string& id, const std::string& title, const std::string& y_label,
                         const std::vector<std::pair<std::string, std::vector<double>>>& groups, double y_min,
                         double y_max) {
  Frame f;
  f.right = 20;
  f.bottom = 110;
  f.height = 420;
  f.x0 = -0.5;
  f.x1 = groups.empty() ? 0.5 : groups.size() - 0.5;
  f.y0 = y_min;
  f.y1 = y_max;
  std::string out = fmt::format("<svg class=\"plot\" id=\"{}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\">\n",
                                id, f.width, f.height);
  out += Axes(f, title, "", y_label);
  for (size_t g = 0; g < groups.size(); ++g) {
    const auto& values = groups[g].second;
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < values.size(); ++i) {
      if (!std::isfinite(values[i])) continue;
      // Deterministic horizontal jitter so equal values stay visible.
      const double jitter = (static_cast<double>((i * 7919) % 11) / 10.0 - 0.5) * 0.3;
      out += fmt::format("<circle class=\"dot\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\" fill-opacity=\"0.7\"/>\n",
                         f.X(g + jitter), f.Y(std::clamp(values[i], y_min, y_max)), Colour(g));
      sum += values[i];
      ++n;
    }
    if (n > 0) {
      const double y = f.Y(std::clamp(sum / n, y_min, y_max));
      out += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#000\" stroke-width=\"2\"/>\n",
                         f.X(g - 0.3), y, f.X(g + 0.3), y);
    }
    const double lx = f.X(g), ly = f.height - f.bottom + 12;
    out += fmt::format("<text x=\"{0:.1f}\" y=\"{1:.1f}\" font-size=\"10\" text-anchor=\"end\" transform=\"rotate(-40 {0:.1f} {1:.1f})\">{2}</text>\n",
                       lx, ly, Esc(groups[g].first));
  }
  return out + "</svg>\n";
}

std::string RenderReportHtml(const ReproduceResult& result) {
  std::string body;
  body += "<h1>lt3d: reproduction of <i>Long-Term 3D Point Tracking By Cost Volume Fusion</i></h1>\n";
  body += "<p>Every harness number below was computed by this run on the data named in each table; the paper's numbers "
          "are shown in their own columns for comparison only.</p>\n<h2>Stages</h2>\n<ul>\n";
  for (const auto& s : result.stages) {
    body += fmt::format("<li class=\"stage {}\"><b>{}</b>: {}</li>\n", s.ran ? "ran" : "not-run", Esc(s.name), Esc(s.note));
  }
  body += "</ul>\n";

  // δ vs threshold (kubric, seed3d).
  std::vector<LineSeries> delta_series, novel_series;
  for (const auto& [method, roles] : result.summaries) {
    auto r = roles.find("kubric");
    if (r == roles.end()) continue;
    auto seed = r->second.find("seed3d");
    if (seed != r->second.end()) {
      LineSeries s{method, {}};
      for (int cm : {1, 2, 4, 8, 16}) {
        auto v = seed->second.find(fmt::format("delta_{}cm", cm));
        s.y.push_back(v == seed->second.end() ? std::nan("") : v->second.mean);
      }
      delta_series.push_back(s);
    }
    auto nv = r->second.find("novelview");
    if (nv != r->second.end()) {
      LineSeries s{method, {}};
      for (int a : {0, 15, 30, 45, 60, 75, 90}) {
        auto v = nv->second.find(fmt::format("delta_avg_{}deg", a));
        s.y.push_back(v == nv->second.end() ? std::nan("") : v->second.mean);
      }
      novel_series.push_back(s);
    }
  }
  body += "<h2>Plots</h2>\n";
  body += SvgLinePlot("plot-delta-threshold", "3D δ vs threshold (synthetic kubric)", "threshold (cm)",
                      "share of visible points within", {1, 2, 4, 8, 16}, delta_series, 0, 1);
  body += SvgLinePlot("plot-novel-view", "Novel view: 2D δavg vs camera rotation", "rotation about world z (deg)",
                      "2D δavg", {0, 15, 30, 45, 60, 75, 90}, novel_series, 0, 1);
  std::vector<std::pair<std::string, std::vector<double>>> groups(result.kubric_delta_avg_per_video.begin(),
                                                                  result.kubric_delta_avg_per_video.end());
  body += SvgStripPlot("plot-per-video", "Per-video 3D δavg (synthetic kubric); bar = mean", "3D δavg", groups, 0, 1);

  body += "<h2>Tables</h2>\n";
  for (const auto& t : result.tables) body += fmt::format("<h3>{}</h3>\n", Esc(t.title)) + t.ToHtml();

  if (!result.renders.empty()) {
    body += "<h2>Trajectory renders</h2>\n<div class=\"renders\">\n";
    for (const auto& r : result.renders) {
      const std::string p = r.string();
      if (r.extension() == ".png") {
        body += fmt::format("<figure><img class=\"render\" src=\"{0}\" alt=\"{0}\"><figcaption>{0}</figcaption></figure>\n", Esc(p));
      } else {
        body += fmt::format("<p><a href=\"{0}\">{0}</a></p>\n", Esc(p));
      }
    }
    body += "</div>\n";
  }

  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>lt3d report</title>\n<style>\n"
         "body{font-family:sans-serif;margin:2em;max-width:1400px}table{border-collapse:collapse;margin:1em 0}"
         "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px}td.paper{color:#666}td.note{font-size:11px;color:#a33}"
         "caption{text-align:left;font-weight:bold;padding:4px}svg.plot{display:block;margin:1em 0}"
         "img.render{max-width:100%;border:1px solid #ccc}li.not-run{color:#a33}\n</style></head><body>\n" +
         body + "</body></html>\n";
}

void WriteReportHtml(const std::filesystem::path& path, const ReproduceResult& result) {
  WriteFileAtomic(path, RenderReportHtml(result));
}

}  // namespace lt3d::reports
