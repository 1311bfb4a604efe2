#include "reports/compare.h"

#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "core/error.h"

namespace lt3d::reports {
namespace fs = std::filesystem;

namespace {

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  LT3D_CHECK_INPUT(in.good(), IoError, "{}: cannot open", path.string());
  try {
    nlohmann::json j;
    in >> j;
    return j;
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(fmt::format("{}: not valid JSON ({})", path.string(), e.what()));
  }
}

void Flatten(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, double>>& out) {
  if (j.is_object()) {
    // Summaries hold {mean, ci_low, ci_high, num_videos}: compare the mean and the video count.
    if (j.contains("mean")) {
      out.emplace_back(prefix, j["mean"].is_number() ? j["mean"].get<double>() : std::nan(""));
      if (j.contains("num_videos") && j["num_videos"].is_number()) {
        out.emplace_back(prefix + "#videos", j["num_videos"].get<double>());
      }
      return;
    }
    for (const auto& [k, v] : j.items()) Flatten(v, prefix.empty() ? k : prefix + "/" + k, out);
  } else if (j.is_number()) {
    out.emplace_back(prefix, j.get<double>());
  } else if (j.is_null()) {
    out.emplace_back(prefix, std::nan(""));
  }
}

// Lower is better for errors; higher for accuracies, δ, survival, Jaccard.
bool LowerIsBetter(const std::string& key) {
  for (const char* k : {"EPE", "median_l2", "Outliers", "error"}) {
    if (key.find(k) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

double Tolerances::For(const std::string& key) const {
  double tol = default_abs;
  for (const auto& r : rules) {
    if (key.find(r.match) != std::string::npos) tol = r.abs;
  }
  return tol;
}

Tolerances Tolerances::FromJson(const nlohmann::json& j, const std::string& source) {
  Tolerances t;
  LT3D_CHECK_INPUT(j.is_object(), FormatError, "{}: a tolerance file must be a JSON object", source);
  if (j.contains("default")) {
    LT3D_CHECK_INPUT(j["default"].is_object() && j["default"].contains("abs") && j["default"]["abs"].is_number(),
                     FormatError, "{}: 'default' must be {{\"abs\": number}}", source);
    t.default_abs = j["default"]["abs"].get<double>();
  }
  if (j.contains("rules")) {
    LT3D_CHECK_INPUT(j["rules"].is_array(), FormatError, "{}: 'rules' must be a list", source);
    for (const auto& r : j["rules"]) {
      LT3D_CHECK_INPUT(r.is_object() && r.contains("match") && r["match"].is_string() && r.contains("abs") &&
                           r["abs"].is_number(),
                       FormatError, "{}: each rule needs a string 'match' and a number 'abs'", source);
      t.rules.push_back({r["match"].get<std::string>(), r["abs"].get<double>()});
    }
  }
  LT3D_CHECK_INPUT(t.default_abs >= 0, FormatError, "{}: tolerances must be >= 0", source);
  for (const auto& r : t.rules) LT3D_CHECK_INPUT(r.abs >= 0, FormatError, "{}: tolerances must be >= 0", source);
  return t;
}

Tolerances Tolerances::Load(const fs::path& path) { return FromJson(ReadJson(path), path.string()); }

std::vector<std::pair<std::string, double>> FlattenResults(const nlohmann::json& results) {
  std::vector<std::pair<std::string, double>> out;
  if (results.contains("methods")) Flatten(results["methods"], "", out);
  if (results.contains("summary")) Flatten(results["summary"], "", out);
  return out;
}

CompareResult CompareResults(const nlohmann::json& old_results, const nlohmann::json& new_results,
                             const Tolerances& tolerances) {
  std::map<std::string, double> old_values, new_values;
  for (const auto& [k, v] : FlattenResults(old_results)) old_values[k] = v;
  for (const auto& [k, v] : FlattenResults(new_results)) new_values[k] = v;
  CompareResult result;
  for (const auto& [key, ov] : old_values) {
    Difference d;
    d.key = key;
    d.old_value = ov;
    d.tolerance = tolerances.For(key);
    auto it = new_values.find(key);
    if (it == new_values.end()) {
      d.new_value = std::nan("");
      d.status = "only in old";
      d.failure = true;
    } else {
      ++result.compared;
      d.new_value = it->second;
      const bool old_nan = std::isnan(ov), new_nan = std::isnan(d.new_value);
      if (old_nan && new_nan) continue;
      if (old_nan != new_nan) {
        d.status = "changed";
        d.failure = true;
      } else {
        const double delta = d.new_value - ov;
        if (delta == 0) continue;
        const bool better = LowerIsBetter(key) ? delta < 0 : delta > 0;
        d.status = better ? "improved" : "regressed";
        d.failure = std::abs(delta) > d.tolerance;
      }
    }
    result.differences.push_back(d);
  }
  for (const auto& [key, nv] : new_values) {
    if (old_values.count(key)) continue;
    result.differences.push_back({key, std::nan(""), nv, tolerances.For(key), "only in new", true});
  }
  for (const auto& d : result.differences) result.failures += d.failure ? 1 : 0;
  return result;
}

CompareResult CompareResultFiles(const fs::path& old_path, const fs::path& new_path, const Tolerances& tolerances) {
  const nlohmann::json old_results = ReadJson(old_path);
  const nlohmann::json new_results = ReadJson(new_path);
  LT3D_CHECK_INPUT(!FlattenResults(old_results).empty(), FormatError,
                   "{}: holds no 'methods' or 'summary' values (expected a results.json of lt3d reproduce or eval)",
                   old_path.string());
  LT3D_CHECK_INPUT(!FlattenResults(new_results).empty(), FormatError,
                   "{}: holds no 'methods' or 'summary' values (expected a results.json of lt3d reproduce or eval)",
                   new_path.string());
  return CompareResults(old_results, new_results, tolerances);
}

std::string CompareResult::Report() const {
  std::string out;
  for (const auto& d : differences) {
    out += fmt::format("{} {:<70} {:>12.6g} -> {:<12.6g} ({}, tolerance {:g})\n", d.failure ? "FAIL" : "  ok", d.key,
                       d.old_value, d.new_value, d.status, d.tolerance);
  }
  out += fmt::format("{} values compared, {} moved, {} beyond tolerance\n", compared, differences.size(), failures);
  return out;
}

nlohmann::json CompareResult::ToJson() const {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j{{"compared", compared}, {"failures", failures}, {"differences", nlohmann::json::array()}};
  for (const auto& d : differences) {
    j["differences"].push_back({{"key", d.key}, {"old", num(d.old_value)}, {"new", num(d.new_value)},
                                {"tolerance", d.tolerance}, {"status", d.status}, {"failure", d.failure}});
  }
  return j;
}

}  // namespace lt3d::reports
