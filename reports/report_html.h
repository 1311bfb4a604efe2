// report.html: the regenerated tables, SVG plots (3D δ vs threshold per method, novel-view δavg vs
// angle, per-video distributions) and the trajectory renders, in one self-contained page (plots
// are inline SVG; renders are linked files beside it).
#pragma once

#include <filesystem>
#include <string>

#include "reports/reproduce.h"

namespace lt3d::reports {

// A line plot as inline SVG: one polyline per series over shared x values; NaN breaks a line.
struct LineSeries {
  std::string name;
  std::vector<double> y;
};
std::string SvgLinePlot(const std::string& id, const std::string& title, const std::string& x_label,
                        const std::string& y_label, const std::vector<double>& x, const std::vector<LineSeries>& series,
                        double y_min, double y_max);

// A strip plot (one column of dots per group, with the mean marked) as inline SVG.
std::string SvgStripPlot(const std::string& id, const std::string& title, const std::string& y_label,
                         const std::vector<std::pair<std::string, std::vector<double>>>& groups, double y_min,
                         double y_max);

std::string RenderReportHtml(const ReproduceResult& result);
void WriteReportHtml(const std::filesystem::path& path, const ReproduceResult& result);

}  // namespace lt3d::reports
