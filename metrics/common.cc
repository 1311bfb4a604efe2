#include "metrics/common.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace lt3d::metrics {

QueryMode ParseQueryMode(const std::string& name) {
  if (name == "first") return QueryMode::kFirst;
  if (name == "strided") return QueryMode::kStrided;
  throw InvalidArgument(fmt::format("query mode '{}': expected 'first' or 'strided'", name));
}

std::string QueryModeName(QueryMode mode) {
  return mode == QueryMode::kFirst ? "first" : "strided";
}

void CheckSameShape(const TrackSet& gt, const TrackSet& pred, const char* what) {
  const std::string gt_error = gt.Validate();
  LT3D_CHECK_INPUT(gt_error.empty(), InvalidArgument, "{}: ground truth: {}", what, gt_error);
  const std::string pred_error = pred.Validate();
  LT3D_CHECK_INPUT(pred_error.empty(), InvalidArgument, "{}: prediction: {}", what, pred_error);
  LT3D_CHECK_INPUT(gt.num_tracks == pred.num_tracks && gt.num_frames == pred.num_frames,
                   InvalidArgument,
                   "{}: ground truth has {} tracks x {} frames, prediction {} x {}",
                   what,
                   gt.num_tracks,
                   gt.num_frames,
                   pred.num_tracks,
                   pred.num_frames);
}

double NanMedian(std::vector<double>& values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }),
               values.end());
  const size_t n = values.size();
  if (n == 0) return NaN();
  auto mid = values.begin() + n / 2;
  std::nth_element(values.begin(), mid, values.end());
  const double upper = *mid;
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), mid);
  return (lower + upper) / 2;
}

nlohmann::json JsonNumber(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json MetricMapToJson(const MetricMap& values) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, value] : values) out[name] = JsonNumber(value);
  return out;
}

nlohmann::json TrackwiseToJson(const std::map<std::string, std::vector<double>>& values) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, per_track] : values) {
    nlohmann::json arr = nlohmann::json::array();
    for (double v : per_track) arr.push_back(JsonNumber(v));
    out[name] = std::move(arr);
  }
  return out;
}

}  // namespace lt3d::metrics
