// `lt3d compare OLD.json NEW.json`: the differences between two results bundles (of `lt3d
// reproduce` or `lt3d eval`), per method and metric, and whether any exceeds its tolerance. CI
// compares `reproduce --quick` against the golden bundle in reports/golden/, so a change that moves
// a metric has to update the golden file deliberately.
//
// Values compared: every number under "methods" (reproduce: method/role/family/metric/mean) or
// "summary" (eval: family/metric/mean), flattened to slash-separated keys. A key present in one
// file only counts as a failure. Tolerance file (JSON):
//   {"default": {"abs": 1e-9}, "rules": [{"match": "klt+", "abs": 0.005}, ...]}
// A rule applies when its "match" text occurs in the key; the last matching rule wins.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lt3d::reports {

struct ToleranceRule {
  std::string match;
  double abs = 0;
};

struct Tolerances {
  double default_abs = 1e-9;
  std::vector<ToleranceRule> rules;

  double For(const std::string& key) const;
  static Tolerances FromJson(const nlohmann::json& j, const std::string& source);
  static Tolerances Load(const std::filesystem::path& path);
};

struct Difference {
  std::string key;
  double old_value = 0, new_value = 0;  // NaN when absent or null
  double tolerance = 0;
  std::string status;  // "changed", "regressed", "improved", "only in old", "only in new"
  bool failure = false;
};

struct CompareResult {
  int compared = 0;
  std::vector<Difference> differences;  // every key whose value moved at all, and failures
  int failures = 0;

  std::string Report() const;
  nlohmann::json ToJson() const;
};

// Flattens the comparable numbers of a results bundle into key -> value (NaN for null).
std::vector<std::pair<std::string, double>> FlattenResults(const nlohmann::json& results);

CompareResult CompareResults(const nlohmann::json& old_results, const nlohmann::json& new_results,
                             const Tolerances& tolerances);
CompareResult CompareResultFiles(const std::filesystem::path& old_path, const std::filesystem::path& new_path,
                                 const Tolerances& tolerances);

}  // namespace lt3d::reports
