// The paper's tables and report.html checked by value: a hand-made results bundle (the "methods"
// section of results.json) in, specific cells out, in Markdown, LaTeX and the HTML. The values of
// the bundle are distinct (but for a 2D tracker's occlusion accuracy, the same under every
// interpolation), so a cell taken from the wrong method, interpolation, metric or bound shows a
// different number.
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "reports/paper_tables.h"
#include "reports/report_html.h"
#include "reports/reproduce.h"

namespace lt3d::reports {
namespace {

const char* kBundle = R"({
  "klt+bilinear": {"kubric": {"seed3d": {
      "occlusion_accuracy": {"mean": 0.8123, "ci_low": 0.7702, "ci_high": 0.8514, "num_videos": 3},
      "delta_avg": {"mean": 0.6131, "ci_low": 0.5504, "ci_high": 0.6742, "num_videos": 3},
      "delta_avg_occluded": {"mean": null, "ci_low": null, "ci_high": null, "num_videos": 0},
      "delta_avg_moving": {"mean": 0.2113, "ci_low": 0.1702, "ci_high": 0.2514, "num_videos": 3},
      "delta_avg_static": {"mean": 0.8921, "ci_low": 0.8512, "ci_high": 0.9333, "num_videos": 3},
      "delta_avg_occluded_moving": {"mean": null, "ci_low": null, "ci_high": null, "num_videos": 0}}}},
  "klt+nearest": {"kubric": {"seed3d": {
      "occlusion_accuracy": {"mean": 0.8123, "ci_low": 0.7702, "ci_high": 0.8514, "num_videos": 3},
      "delta_avg": {"mean": 0.6049, "ci_low": 0.5412, "ci_high": 0.6633, "num_videos": 3},
      "delta_avg_occluded": {"mean": 0.0871, "ci_low": 0.0612, "ci_high": 0.1133, "num_videos": 3},
      "delta_avg_moving": {"mean": 0.2031, "ci_low": 0.1652, "ci_high": 0.2407, "num_videos": 3},
      "delta_avg_static": {"mean": 0.8844, "ci_low": 0.8401, "ci_high": 0.9212, "num_videos": 3},
      "delta_avg_occluded_moving": {"mean": 0.0312, "ci_low": 0.0201, "ci_high": 0.0433, "num_videos": 3}}}},
  "dis+bilinear": {"kubric": {"seed3d": {
      "occlusion_accuracy": {"mean": 0.7012, "ci_low": 0.6521, "ci_high": 0.7433, "num_videos": 3},
      "delta_avg": {"mean": 0.4437, "ci_low": 0.4013, "ci_high": 0.4891, "num_videos": 3},
      "delta_avg_occluded": {"mean": 0.1021, "ci_low": 0.0802, "ci_high": 0.1236, "num_videos": 3},
      "delta_avg_moving": {"mean": 0.1522, "ci_low": 0.1201, "ci_high": 0.1833, "num_videos": 3},
      "delta_avg_static": {"mean": 0.7011, "ci_low": 0.6523, "ci_high": 0.7519, "num_videos": 3},
      "delta_avg_occluded_moving": {"mean": 0.0433, "ci_low": 0.0301, "ci_high": 0.0577, "num_videos": 3}}}},
  "chain-gt": {"kubric": {"seed3d": {
      "occlusion_accuracy": {"mean": 0.9312, "ci_low": 0.9101, "ci_high": 0.9523, "num_videos": 3},
      "delta_avg": {"mean": 0.9012, "ci_low": 0.8813, "ci_high": 0.9224, "num_videos": 3},
      "delta_avg_occluded": {"mean": 0.7011, "ci_low": 0.6612, "ci_high": 0.7433, "num_videos": 3},
      "delta_avg_moving": {"mean": 0.8512, "ci_low": 0.8201, "ci_high": 0.8833, "num_videos": 3},
      "delta_avg_static": {"mean": 0.9411, "ci_low": 0.9202, "ci_high": 0.9633, "num_videos": 3},
      "delta_avg_occluded_moving": {"mean": 0.6523, "ci_low": 0.6101, "ci_high": 0.6944, "num_videos": 3}}}},
  "nsfp": {"flyingthings": {"sceneflow": {
      "EPE3D": {"mean": 0.05123, "ci_low": 0.04331, "ci_high": 0.06012, "num_videos": 4},
      "Acc3DS": {"mean": 0.4112, "ci_low": 0.3521, "ci_high": 0.4733, "num_videos": 4}}}}
})";

// The bundle read the way results.json writes it (reports/reproduce.cc ReproduceResult::ToJson).
HarnessSummaries FromBundle(const nlohmann::json& methods) {
  auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::nan(""); };
  HarnessSummaries s;
  for (const auto& [method, roles] : methods.items()) {
    for (const auto& [role, families] : roles.items()) {
      for (const auto& [family, metrics] : families.items()) {
        for (const auto& [name, v] : metrics.items()) {
          s[method][role][family][name] = {num(v["mean"]), num(v["ci_low"]), num(v["ci_high"]), v["num_videos"].get<int>()};
        }
      }
    }
  }
  return s;
}

TableContext Context() {
  TableContext ctx;
  ctx.data = {{"kubric", "hand-made bundle"}, {"flyingthings", "hand-made pairs"}};
  ctx.num_videos = {{"kubric", 3}, {"flyingthings", 4}};
  ctx.trackers_2d = {"klt", "dis"};
  ctx.interps = {"bilinear", "nearest"};
  ctx.methods_3d = {"chain-gt"};
  ctx.absent = {{"tracker", "built without LibTorch"}};
  return ctx;
}

const Table& Find(const std::vector<Table>& tables, const std::string& id) {
  for (const auto& t : tables) {
    if (t.id == id) return t;
  }
  FAIL("no table " << id);
  return tables.front();
}

// The line of `text` that starts with `prefix` (empty when there is none).
std::string LineStarting(const std::string& text, const std::string& prefix) {
  size_t at = text.find("\n" + prefix);
  if (at == std::string::npos) return "";
  ++at;
  return text.substr(at, text.find('\n', at) - at);
}

TEST_CASE("tables: Markdown cells are the bundle's mean and interval, or missing with the reason") {
  const std::vector<Table> tables = BuildPaperTables(FromBundle(nlohmann::json::parse(kBundle)), Context());
  const std::string md = Find(tables, "kubric3d").ToMarkdown();
  CHECK(md.find("Data: hand-made bundle (3 videos).") != std::string::npos);
  CHECK(LineStarting(md, "| KLT + bilinear depth |") ==
        "| KLT + bilinear depth | — | — | — | — | — | — | 81.2 [77.0, 85.1] | 61.3 [55.0, 67.4] | — | "
        "21.1 [17.0, 25.1] | 89.2 [85.1, 93.3] | — | "
        "delta_avg_occluded undefined on this data; delta_avg_occluded_moving undefined on this data |");
  CHECK(LineStarting(md, "| DIS flow chaining + bilinear depth |") ==
        "| DIS flow chaining + bilinear depth | — | — | — | — | — | — | 70.1 [65.2, 74.3] | 44.4 [40.1, 48.9] | "
        "10.2 [8.0, 12.4] | 15.2 [12.0, 18.3] | 70.1 [65.2, 75.2] | 4.3 [3.0, 5.8] |  |");
  CHECK(LineStarting(md, "| Chaining GT flow + noise (oracle) |") ==
        "| Chaining GT flow + noise (oracle) | — | — | — | — | — | — | 93.1 [91.0, 95.2] | 90.1 [88.1, 92.2] | "
        "70.1 [66.1, 74.3] | 85.1 [82.0, 88.3] | 94.1 [92.0, 96.3] | 65.2 [61.0, 69.4] |  |");
  CHECK(LineStarting(md, "| lt3d tracker (the paper's method + static gate + 2D-flow cue) |") ==
        "| lt3d tracker (the paper's method + static gate + 2D-flow cue) | 93.4 | 73.8 | 44.4 | — | — | — | — | — | — | — | — | — | "
        "built without LibTorch |");
  CHECK(LineStarting(md, "| TAPIR, lifted (bilinear) |") ==
        "| TAPIR, lifted (bilinear) | 96.5 | 46.9 | 3.8 | — | — | — | — | — | — | — | — | — | tapir+bilinear was not run |");

  // The interpolation ablation takes each interpolation's own numbers.
  const std::string interp = Find(tables, "interp").ToMarkdown();
  CHECK(LineStarting(interp, "| KLT + nearest depth |") ==
        "| KLT + nearest depth | — | — | — | — | — | — | 81.2 [77.0, 85.1] | 60.5 [54.1, 66.3] | 8.7 [6.1, 11.3] | "
        "20.3 [16.5, 24.1] | 88.4 [84.0, 92.1] | 3.1 [2.0, 4.3] |  |");
  CHECK(LineStarting(interp, "| DIS flow chaining + nearest depth |") ==
        "| DIS flow chaining + nearest depth | — | — | — | — | — | — | — | — | — | — | — | — | dis+nearest was not run |");

  // A family the bundle does not hold, and a role it has no videos of.
  const std::string kubric2d = Find(tables, "kubric2d").ToMarkdown();
  CHECK(LineStarting(kubric2d, "| KLT + bilinear depth |") ==
        "| KLT + bilinear depth | — | — | — | — | — | — | — | — | tapvid2d metrics were not computed; "
        "tapvid2d_occluded metrics were not computed |");
  CHECK(LineStarting(Find(tables, "odyssey3d").ToMarkdown(), "| KLT + bilinear depth |")
            .find("no odyssey videos in this run") != std::string::npos);

  // Metres, not percent.
  CHECK(LineStarting(Find(tables, "sceneflow").ToMarkdown(), "| Neural Scene Flow Prior (lt3d) |") ==
        "| Neural Scene Flow Prior (lt3d) | — | — | — | 0.0512 [0.0433, 0.0601] | 41.1 [35.2, 47.3] | — | "
        "Acc3DR undefined on this data |");
}

TEST_CASE("tables: LaTeX and the tables' JSON carry the same cells") {
  const std::vector<Table> tables = BuildPaperTables(FromBundle(nlohmann::json::parse(kBundle)), Context());
  const Table& kubric3d = Find(tables, "kubric3d");
  const std::string tex = kubric3d.ToLatex();
  CHECK(tex.find("\\begin{tabular}{lccccccccccccl}") != std::string::npos);
  CHECK(LineStarting(tex, " KLT + bilinear depth &") ==
        " KLT + bilinear depth & — & — & — & — & — & — & 81.2 [77.0, 85.1] & 61.3 [55.0, 67.4] & -- & "
        "21.1 [17.0, 25.1] & 89.2 [85.1, 93.3] & -- & "
        "delta\\_avg\\_occluded undefined on this data; delta\\_avg\\_occluded\\_moving undefined on this data \\\\");
  CHECK(LineStarting(tex, " lt3d tracker (the paper's method + static gate + 2D-flow cue) &") ==
        " lt3d tracker (the paper's method + static gate + 2D-flow cue) & 93.4 & 73.8 & 44.4 & — & — & — & -- & -- & -- & -- & -- & -- & "
        "built without LibTorch \\\\");
  CHECK(LineStarting(Find(tables, "sceneflow").ToLatex(), " Neural Scene Flow Prior (lt3d) &")
            .find(" & 0.0512 [0.0433, 0.0601] & 41.1 [35.2, 47.3] & -- & ") != std::string::npos);

  const nlohmann::json j = kubric3d.ToJson();
  bool found = false;
  for (const auto& row : j["rows"]) {
    if (row["method"] != "KLT + bilinear depth") continue;
    found = true;
    CHECK(row["lt3d"]["delta_avg"]["value"] == 0.6131);
    CHECK(row["lt3d"]["delta_avg"]["ci_low"] == 0.5504);
    CHECK(row["lt3d"]["delta_avg"]["ci_high"] == 0.6742);
    CHECK(row["lt3d"]["delta_avg_occluded"]["value"].is_null());
    CHECK(row["lt3d"]["delta_avg_occluded"]["missing"] == "delta_avg_occluded undefined on this data");
  }
  CHECK(found);
}

TEST_CASE("report.html: each table's cells, in the table they belong to") {
  ReproduceResult result;
  result.summaries = FromBundle(nlohmann::json::parse(kBundle));
  result.tables = BuildPaperTables(result.summaries, Context());
  result.stages.push_back({"tracker", false, "built without LibTorch"});
  result.kubric_delta_avg_per_video = {{"klt+bilinear", {0.55, 0.61, 0.68}}};
  const std::string html = RenderReportHtml(result);

  auto table_html = [&](const std::string& id) {
    const size_t begin = html.find("<table class=\"paper-table\" id=\"table-" + id + "\">");
    REQUIRE(begin != std::string::npos);
    return html.substr(begin, html.find("</table>", begin) - begin);
  };
  const std::string kubric3d = table_html("kubric3d");
  CHECK(kubric3d.find("<caption>3D Kubric — hand-made bundle (3 videos)</caption>") != std::string::npos);
  CHECK(LineStarting(kubric3d, "<tr><td>KLT + bilinear depth</td>") ==
        "<tr><td>KLT + bilinear depth</td><td class=\"paper\">—</td><td class=\"paper\">—</td>"
        "<td class=\"paper\">—</td><td class=\"paper\">—</td><td class=\"paper\">—</td><td class=\"paper\">—</td>"
        "<td class=\"lt3d\">81.2 [77.0, 85.1]</td><td class=\"lt3d\">61.3 [55.0, 67.4]</td>"
        "<td class=\"lt3d\">—</td><td class=\"lt3d\">21.1 [17.0, 25.1]</td><td class=\"lt3d\">89.2 [85.1, 93.3]</td>"
        "<td class=\"lt3d\">—</td><td class=\"note\">delta_avg_occluded undefined on this data; "
        "delta_avg_occluded_moving undefined on this data</td></tr>");
  CHECK(LineStarting(kubric3d, "<tr><td>lt3d tracker (the paper's method + static gate + 2D-flow cue)</td>") ==
        "<tr><td>lt3d tracker (the paper's method + static gate + 2D-flow cue)</td><td class=\"paper\">93.4</td><td class=\"paper\">73.8</td>"
        "<td class=\"paper\">44.4</td><td class=\"paper\">—</td><td class=\"paper\">—</td><td class=\"paper\">—</td>"
        "<td class=\"lt3d\">—</td><td class=\"lt3d\">—</td><td class=\"lt3d\">—</td>"
        "<td class=\"lt3d\">—</td><td class=\"lt3d\">—</td><td class=\"lt3d\">—</td>"
        "<td class=\"note\">built without LibTorch</td></tr>");
  CHECK(LineStarting(table_html("interp"), "<tr><td>KLT + nearest depth</td>")
            .find("<td class=\"lt3d\">60.5 [54.1, 66.3]</td><td class=\"lt3d\">8.7 [6.1, 11.3]</td>") !=
        std::string::npos);
  CHECK(LineStarting(table_html("sceneflow"), "<tr><td>Neural Scene Flow Prior (lt3d)</td>")
            .find("<td class=\"lt3d\">0.0512 [0.0433, 0.0601]</td>") != std::string::npos);
  CHECK(html.find("<li class=\"stage not-run\"><b>tracker</b>: built without LibTorch</li>") != std::string::npos);
  // The δ-vs-threshold plot has a series per kubric method of the bundle with seed3d values.
  CHECK(html.find("<title>klt+bilinear</title>") != std::string::npos);
  CHECK(html.find("<title>nsfp</title>") == std::string::npos);
}

}  // namespace
}  // namespace lt3d::reports
