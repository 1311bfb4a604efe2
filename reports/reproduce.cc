#include "reports/reproduce.h"

#include <chrono>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/progress.h"
#include "synth/synth.h"

namespace lt3d::reports {
namespace fs = std::filesystem;

std::string ReproduceOptions::Validate() const {
  if (out_dir.empty()) return "the output folder must not be empty";
  return EffectiveSuite().Validate();
}

nlohmann::json ReproduceResult::ToJson() const {
  nlohmann::json j;
  j["seconds"] = seconds;
  for (const auto& d : data) {
    j["data"].push_back({{"role", d.role},
                         {"name", d.name},
                         {"path", d.path.string()},
                         {"num_frames", d.num_frames},
                         {"num_tracks_or_pairs", d.num_tracks},
                         {"cached", d.cached}});
  }
  for (const auto& s : stages) j["stages"].push_back({{"name", s.name}, {"ran", s.ran}, {"note", s.note}});
  return j;
}

std::string ReproduceResult::Summary() const {
  std::string out;
  int cached = 0;
  for (const auto& d : data) cached += d.cached ? 1 : 0;
  out += fmt::format("data: {} synthetic test files ({} reused from cache)\n", data.size(), cached);
  for (const auto& s : stages) out += fmt::format("  [{}] {}: {}\n", s.ran ? "done" : "----", s.name, s.note);
  out += fmt::format("total {:.1f} s\n", seconds);
  return out;
}

namespace {

// Generates (or finds cached) one synthetic test file.
DataEntry MakeData(const SuiteEntry& entry, const fs::path& data_dir, bool force) {
  DataEntry d;
  d.role = entry.role;
  d.name = entry.options.SequenceName();
  d.path = data_dir / entry.role / (d.name + ".h5");
  if (!force && fs::exists(d.path) && IsLt3dHdf5(d.path)) {
    d.cached = true;
    if (entry.role == "flyingthings") {
      d.num_tracks = static_cast<int>(ReadSceneFlowPairsHdf5(d.path).size());
    } else {
      Sequence seq = ReadSequenceHdf5(d.path);
      d.num_frames = seq.NumFrames();
      d.num_tracks = seq.gt ? seq.gt->num_tracks : 0;
    }
    return d;
  }
  if (entry.role == "flyingthings") {
    auto pairs = synth::GenerateSceneFlowPairs(entry.options);
    WriteSceneFlowPairsHdf5(d.path, pairs);
    d.num_tracks = static_cast<int>(pairs.size());
  } else {
    Sequence seq = synth::GenerateSequence(entry.options);
    WriteSequenceHdf5(d.path, seq);
    d.num_frames = seq.NumFrames();
    d.num_tracks = seq.gt ? seq.gt->num_tracks : 0;
  }
  return d;
}

}  // namespace

ReproduceResult RunReproduce(const ReproduceOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "reproduce: {}", why);
  const auto start = std::chrono::steady_clock::now();
  ReproduceResult result;

  const auto suite = SyntheticTestSuite(options.EffectiveSuite());
  {
    Progress progress("synthetic data", static_cast<long>(suite.size()));
    for (const auto& entry : suite) {
      result.data.push_back(MakeData(entry, options.out_dir / "data", options.force));
      progress.Tick();
    }
  }
  result.stages.push_back({"synthetic data", true,
                           fmt::format("{} test files under {}", suite.size(), (options.out_dir / "data").string())});
  result.stages.push_back({"methods", false, "not built yet: baselines and the 3D tracker come with issues 5 and 6"});
  result.stages.push_back({"metrics", false, "not built yet: the metrics suite comes with issue 4"});
  result.stages.push_back({"tables and report", false, "not built yet: tables and report.html come with issue 7"});

  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteFileAtomic(options.out_dir / "reproduce.json", result.ToJson().dump(2) + "\n");
  return result;
}

}  // namespace lt3d::reports
