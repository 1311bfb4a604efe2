// `lt3d reproduce`: the benchmark end to end on the embedded synthetic suite. Every stage caches
// its outputs per video under the output folder (atomic files: a file that exists is complete),
// so an interrupted run resumes where it stopped.
//
// Output layout (DIR = ReproduceOptions::out_dir):
//   DIR/data/<role>/<video>.h5   the synthetic test videos (canonical HDF5, see docs/hdf5_schema.md)
//   DIR/reproduce.json           what ran: data, stages and their status
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/suite.h"

namespace lt3d::reports {

struct ReproduceOptions {
  std::filesystem::path out_dir = "results";
  bool quick = false;          // the reduced CI suite (SuiteOptions::Quick())
  SuiteOptions suite;          // used when quick is false
  bool force = false;          // regenerate cached outputs

  std::string Validate() const;
  const SuiteOptions& EffectiveSuite() const { return quick ? quick_suite_ : suite; }

 private:
  SuiteOptions quick_suite_ = SuiteOptions::Quick();
};

struct DataEntry {
  std::string role;
  std::string name;
  std::filesystem::path path;
  int num_frames = 0;
  int num_tracks = 0;  // scene-flow files: number of pairs
  bool cached = false;  // found complete from an earlier run
};

struct StageStatus {
  std::string name;
  bool ran = false;
  std::string note;  // what it did, or why it did not run
};

struct ReproduceResult {
  std::vector<DataEntry> data;
  std::vector<StageStatus> stages;
  double seconds = 0;

  nlohmann::json ToJson() const;
  // A few lines for the terminal.
  std::string Summary() const;
};

ReproduceResult RunReproduce(const ReproduceOptions& options);

}  // namespace lt3d::reports
