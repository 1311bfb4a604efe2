// Runner of the golden metric vectors (shared/data/golden/*.json, schema in shared/data/README.md):
// recomputes every case with this module and compares each expected value, and each per-track value
// of `expected_trackwise`, within an absolute tolerance; null must meet NaN.
//
// Supported kinds: tapvid2d, tapvid3d, seed3d, pointodyssey_pips2, sceneflow. Golden query points
// are (t, y, x); their t is rounded to the query frame, as the reference does.
#pragma once

#include <string>
#include <vector>

namespace lt3d::metrics {

struct GoldenMismatch {
  int case_index = 0;
  std::string kind;
  std::string metric;
  int track = -1;       // index into expected_trackwise, -1 for a per-video value
  double expected = 0;  // NaN for null
  double actual = 0;    // NaN for a NaN result
  std::string reason;  // empty for a value outside the tolerance, else why it could not be compared

  std::string ToString() const;
};

struct GoldenCaseReport {
  int index = 0;
  std::string kind;
  int values_checked = 0;
  std::vector<GoldenMismatch> mismatches;

  bool Passed() const { return mismatches.empty(); }
};

struct GoldenReport {
  std::string path;
  std::vector<GoldenCaseReport> cases;

  int NumPassed() const;
  int NumFailed() const;
  int NumValuesChecked() const;
  // "N passed, M failed", counting cases.
  std::string Summary() const;
};

// Throws IoError when the file cannot be read and FormatError when it is not the golden schema.
// A case of an unknown kind, or whose inputs do not fit its kind, is a failed case.
GoldenReport RunGoldenFile(const std::string& path, double tolerance = 1e-6);

}  // namespace lt3d::metrics
