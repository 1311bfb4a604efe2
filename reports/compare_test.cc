#include "reports/compare.h"

#include <catch2/catch.hpp>

#include "core/error.h"

namespace lt3d::reports {
namespace {

nlohmann::json Bundle(double klt_delta, double epe) {
  return {{"methods",
           {{"klt+bilinear", {{"kubric", {{"seed3d", {{"delta_avg", {{"mean", klt_delta}, {"ci_low", 0.1}, {"num_videos", 3}}}}}}}}},
            {"nsfp", {{"flyingthings", {{"sceneflow", {{"EPE3D", {{"mean", epe}, {"num_videos", 2}}}}}}}}}}}};
}

TEST_CASE("identical bundles compare clean; moved values fail beyond tolerance only") {
  CompareResult same = CompareResults(Bundle(0.5, 0.05), Bundle(0.5, 0.05), Tolerances{});
  CHECK(same.failures == 0);
  CHECK(same.compared == 4);  // two means and two video counts
  CHECK(same.differences.empty());

  CompareResult worse = CompareResults(Bundle(0.5, 0.05), Bundle(0.49, 0.06), Tolerances{});
  REQUIRE(worse.differences.size() == 2);
  CHECK(worse.failures == 2);
  for (const auto& d : worse.differences) CHECK(d.status == "regressed");  // δ down and EPE up are both worse

  CompareResult better = CompareResults(Bundle(0.5, 0.05), Bundle(0.51, 0.04), Tolerances{});
  for (const auto& d : better.differences) CHECK(d.status == "improved");

  Tolerances loose = Tolerances::FromJson({{"default", {{"abs", 1e-9}}}, {"rules", {{{"match", "klt+"}, {"abs", 0.02}}}}},
                                          "tol.json");
  CompareResult within = CompareResults(Bundle(0.5, 0.05), Bundle(0.49, 0.05), loose);
  REQUIRE(within.differences.size() == 1);
  CHECK_FALSE(within.differences[0].failure);
  CHECK(within.failures == 0);
}

TEST_CASE("keys present in one bundle only, and null against a number, are failures") {
  nlohmann::json fewer = Bundle(0.5, 0.05);
  fewer["methods"].erase("nsfp");
  CompareResult r = CompareResults(Bundle(0.5, 0.05), fewer, Tolerances{});
  CHECK(r.failures == 2);
  CHECK(r.differences[0].status == "only in old");
  nlohmann::json with_null = Bundle(0.5, 0.05);
  with_null["methods"]["klt+bilinear"]["kubric"]["seed3d"]["delta_avg"]["mean"] = nullptr;
  CHECK(CompareResults(Bundle(0.5, 0.05), with_null, Tolerances{}).failures == 1);
  CHECK(CompareResults(with_null, with_null, Tolerances{}).failures == 0);
}

TEST_CASE("malformed tolerance files are rejected naming the file") {
  CHECK_THROWS_WITH(Tolerances::FromJson({{"rules", {{{"match", 3}}}}}, "tol.json"),
                    Catch::StartsWith("tol.json: each rule needs"));
  CHECK_THROWS_AS(Tolerances::FromJson({{"default", {{"abs", -1}}}}, "tol.json"), FormatError);
}

}  // namespace
}  // namespace lt3d::reports
