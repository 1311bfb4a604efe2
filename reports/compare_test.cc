#include "reports/compare.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d::reports {
namespace {

const char* kKltKey = "klt+bilinear/kubric/seed3d/delta_avg";
const char* kNsfpKey = "nsfp/flyingthings/sceneflow/EPE3D";

nlohmann::json Bundle(double klt_delta, double epe, int klt_videos = 3) {
  return {{"methods",
           {{"klt+bilinear",
             {{"kubric",
               {{"seed3d",
                 {{"delta_avg", {{"mean", klt_delta}, {"ci_low", 0.1}, {"num_videos", klt_videos}}}}}}}}},
            {"nsfp",
             {{"flyingthings", {{"sceneflow", {{"EPE3D", {{"mean", epe}, {"num_videos", 2}}}}}}}}}}}};
}

const Difference& Find(const CompareResult& r, const std::string& key) {
  const auto it = std::find_if(r.differences.begin(), r.differences.end(),
                               [&](const Difference& d) { return d.key == key; });
  INFO("difference for " << key);
  REQUIRE(it != r.differences.end());
  return *it;
}

TEST_CASE("identical bundles compare clean: four values compared, none moved") {
  const CompareResult same = CompareResults(Bundle(0.5, 0.05), Bundle(0.5, 0.05), Tolerances{});
  CHECK(same.compared == 4);  // two means and two video counts; ci_low is not compared
  CHECK(same.failures == 0);
  CHECK(same.differences.empty());
  CHECK(same.Report() == "4 values compared, 0 moved, 0 beyond tolerance\n");
  const auto flat = FlattenResults(Bundle(0.5, 0.05));
  REQUIRE(flat.size() == 4);
  CHECK(flat[0].first == kKltKey);
  CHECK(flat[1].first == std::string(kKltKey) + "#videos");
  CHECK(flat[1].second == 3);
}

TEST_CASE("moved values: each difference's values, status and failure, and the count") {
  const CompareResult worse = CompareResults(Bundle(0.5, 0.05), Bundle(0.49, 0.06), Tolerances{});
  CHECK(worse.compared == 4);
  REQUIRE(worse.differences.size() == 2);
  CHECK(worse.failures == 2);
  const Difference& klt = Find(worse, kKltKey);
  CHECK(klt.old_value == 0.5);
  CHECK(klt.new_value == 0.49);
  CHECK(klt.status == "regressed");  // δ down is worse
  CHECK(klt.failure);
  CHECK(klt.tolerance == 1e-9);
  CHECK(Find(worse, kNsfpKey).status == "regressed");  // EPE up is worse

  const CompareResult better = CompareResults(Bundle(0.5, 0.05), Bundle(0.51, 0.04), Tolerances{});
  REQUIRE(better.differences.size() == 2);
  CHECK(Find(better, kKltKey).status == "improved");
  CHECK(Find(better, kNsfpKey).status == "improved");
  CHECK(better.failures == 2);  // an improvement beyond tolerance also has to update the golden

  const CompareResult fewer_videos = CompareResults(Bundle(0.5, 0.05), Bundle(0.5, 0.05, 2), Tolerances{});
  REQUIRE(fewer_videos.differences.size() == 1);
  CHECK(fewer_videos.differences[0].key == std::string(kKltKey) + "#videos");
  CHECK(fewer_videos.failures == 1);

  const nlohmann::json j = worse.ToJson();
  CHECK(j["failures"] == 2);
  CHECK(j["compared"] == 4);
  REQUIRE(j["differences"].size() == 2);
  const std::string report = worse.Report();
  CHECK(report.find("FAIL " + std::string(kKltKey)) != std::string::npos);
  CHECK(report.find("4 values compared, 2 moved, 2 beyond tolerance") != std::string::npos);
}

TEST_CASE("tolerance edges: just inside passes, just outside fails; the last matching rule wins") {
  const Tolerances loose = Tolerances::FromJson(
      {{"default", {{"abs", 1e-9}}}, {"rules", {{{"match", "klt+"}, {"abs", 0.02}}}}}, "tol.json");
  CHECK(loose.For(kKltKey) == 0.02);
  CHECK(loose.For(kNsfpKey) == 1e-9);

  // 0.0199 and 0.0201 away from 0.5: 1e-4 either side of the 0.02 tolerance.
  const CompareResult inside = CompareResults(Bundle(0.5, 0.05), Bundle(0.5 - 0.0199, 0.05), loose);
  REQUIRE(inside.differences.size() == 1);  // a move within tolerance is listed, not failed
  CHECK_FALSE(inside.differences[0].failure);
  CHECK(inside.differences[0].status == "regressed");
  CHECK(inside.failures == 0);
  const CompareResult outside = CompareResults(Bundle(0.5, 0.05), Bundle(0.5 - 0.0201, 0.05), loose);
  REQUIRE(outside.differences.size() == 1);
  CHECK(outside.differences[0].failure);
  CHECK(outside.failures == 1);
  // The default tolerance: 1e-10 moved passes, 1e-8 fails.
  CHECK(CompareResults(Bundle(0.5, 0.05), Bundle(0.5, 0.05 + 1e-10), loose).failures == 0);
  CHECK(CompareResults(Bundle(0.5, 0.05), Bundle(0.5, 0.05 + 1e-8), loose).failures == 1);

  const Tolerances ordered = Tolerances::FromJson(
      {{"rules", {{{"match", "klt"}, {"abs", 0.1}}, {{"match", "klt+bilinear/kubric"}, {"abs", 0.001}}}}}, "t");
  CHECK(ordered.For(kKltKey) == 0.001);
  CHECK(CompareResults(Bundle(0.5, 0.05), Bundle(0.49, 0.05), ordered).failures == 1);
  const Tolerances reversed = Tolerances::FromJson(
      {{"rules", {{{"match", "klt+bilinear/kubric"}, {"abs", 0.001}}, {{"match", "klt"}, {"abs", 0.1}}}}}, "t");
  CHECK(reversed.For(kKltKey) == 0.1);
  CHECK(CompareResults(Bundle(0.5, 0.05), Bundle(0.49, 0.05), reversed).failures == 0);
}

TEST_CASE("keys present in one bundle only, and null against a number, are failures") {
  nlohmann::json fewer = Bundle(0.5, 0.05);
  fewer["methods"].erase("nsfp");
  const CompareResult only_old = CompareResults(Bundle(0.5, 0.05), fewer, Tolerances{});
  CHECK(only_old.compared == 2);
  REQUIRE(only_old.differences.size() == 2);  // the mean and the video count of nsfp
  CHECK(only_old.failures == 2);
  const Difference& old_epe = Find(only_old, kNsfpKey);
  CHECK(old_epe.status == "only in old");
  CHECK(old_epe.failure);
  CHECK(old_epe.old_value == 0.05);
  CHECK(std::isnan(old_epe.new_value));

  // The CI golden guard's case: a method the golden file does not hold yet.
  const CompareResult only_new = CompareResults(fewer, Bundle(0.5, 0.05), Tolerances{});
  CHECK(only_new.compared == 2);
  REQUIRE(only_new.differences.size() == 2);
  CHECK(only_new.failures == 2);
  const Difference& new_epe = Find(only_new, kNsfpKey);
  CHECK(new_epe.status == "only in new");
  CHECK(new_epe.failure);
  CHECK(std::isnan(new_epe.old_value));
  CHECK(new_epe.new_value == 0.05);
  // Even an infinite tolerance does not excuse a missing key.
  const Tolerances huge = Tolerances::FromJson({{"default", {{"abs", 1e300}}}}, "t");
  CHECK(CompareResults(fewer, Bundle(0.5, 0.05), huge).failures == 2);

  nlohmann::json with_null = Bundle(0.5, 0.05);
  with_null["methods"]["klt+bilinear"]["kubric"]["seed3d"]["delta_avg"]["mean"] = nullptr;
  const CompareResult to_null = CompareResults(Bundle(0.5, 0.05), with_null, huge);
  REQUIRE(to_null.differences.size() == 1);
  CHECK(to_null.differences[0].status == "changed");
  CHECK(to_null.failures == 1);
  CHECK(CompareResults(with_null, Bundle(0.5, 0.05), huge).failures == 1);
  const CompareResult both_null = CompareResults(with_null, with_null, Tolerances{});
  CHECK(both_null.failures == 0);
  CHECK(both_null.differences.empty());
}

TEST_CASE("eval bundles compare by their summary") {
  const nlohmann::json a = {{"summary", {{"seed3d", {{"delta_avg", {{"mean", 0.7}, {"num_videos", 4}}}}}}}};
  nlohmann::json b = a;
  b["summary"]["seed3d"]["delta_avg"]["mean"] = 0.6;
  const CompareResult r = CompareResults(a, b, Tolerances{});
  CHECK(r.compared == 2);
  REQUIRE(r.differences.size() == 1);
  CHECK(r.differences[0].key == "seed3d/delta_avg");
  CHECK(r.failures == 1);
}

TEST_CASE("files: a bundle with nothing to compare and malformed tolerance files name the file") {
  const auto dir = test::ScratchDir("compare_files");
  const auto good = dir / "good.json", empty = dir / "empty.json";
  std::ofstream(good.string()) << Bundle(0.5, 0.05).dump();
  std::ofstream(empty.string()) << R"({"schema": 1})";
  CHECK(CompareResultFiles(good, good, Tolerances{}).compared == 4);
  CHECK_THROWS_WITH(CompareResultFiles(good, empty, Tolerances{}),
                    Catch::StartsWith(empty.string() + ": holds no 'methods' or 'summary'"));
  CHECK_THROWS_AS(CompareResultFiles(good, dir / "missing.json", Tolerances{}), IoError);
  CHECK_THROWS_WITH(Tolerances::FromJson({{"rules", {{{"match", 3}}}}}, "tol.json"),
                    Catch::StartsWith("tol.json: each rule needs"));
  CHECK_THROWS_AS(Tolerances::FromJson({{"default", {{"abs", -1}}}}, "tol.json"), FormatError);
}

}  // namespace
}  // namespace lt3d::reports
