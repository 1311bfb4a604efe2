// Data manifests: one JSON file per dataset in data_manifest/manifests/ (embedded in the binary at
// build time) that says where a dataset lives under the data root, its splits and their expected
// video counts, what each video must contain, and optionally the SHA-256 of files. CheckDataset
// compares a data root against a manifest; ConvertDataset turns a present dataset into the
// canonical HDF5 files.
//
// Manifest schema (all paths relative to DATA_ROOT/<root>):
//   name, format (the loader, see loaders/registry.h), description, root,
//   splits: [{name, path, count|null}]     count null = no expected count is known
//   entry: {kind: "folder"|"file"|"dataset", required: [names], required_any: [[alternatives]],
//           optional: [names], extension: ".npz" (kind "file")}
//   sequences: {split: [video names]}      optional; checked when present
//   files: [{path, sha256}]                optional; checked by `lt3d data verify`
//   notes
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lt3d::data_manifest {

struct SplitSpec {
  std::string name;
  std::string path;
  std::optional<int> count;
};

struct EntrySpec {
  std::string kind = "folder";  // "folder": one video per sub-folder; "file": one per file;
                                // "dataset": the split folder itself is the one entry
  std::vector<std::string> required;
  std::vector<std::vector<std::string>> required_any;
  std::vector<std::string> optional;
  std::string extension;  // kind "file"
};

struct FileChecksum {
  std::string path;
  std::string sha256;
};

struct Manifest {
  std::string name;
  std::string format;
  std::string description;
  std::string root;
  std::vector<SplitSpec> splits;
  EntrySpec entry;
  std::vector<std::pair<std::string, std::vector<std::string>>> sequences;
  std::vector<FileChecksum> files;
  std::string notes;
};

// Parses a manifest; `source` names it in errors ("pointodyssey.json: 'splits' must be a list").
Manifest ParseManifest(const nlohmann::json& j, const std::string& source);
Manifest LoadManifestFile(const std::filesystem::path& path);
// The manifests shipped in the repository, sorted by name.
const std::vector<Manifest>& BuiltinManifests();
// Throws InvalidArgument listing the known names when `name` is unknown.
const Manifest& FindManifest(const std::string& name);

// Lower-case hex SHA-256 of a file (streamed). Throws IoError when it cannot be read.
std::string Sha256File(const std::filesystem::path& path);

struct VerifyOptions {
  bool check_entries = true;    // look inside every video for its required files
  bool check_checksums = false; // hash the files the manifest lists (slow)
  bool show_progress = false;
};

struct SplitStatus {
  std::string name;
  std::filesystem::path path;
  bool present = false;
  int found = 0;
  std::optional<int> expected;
  std::vector<std::string> incomplete;       // "video: lacks depths" lines
  std::vector<std::string> missing_listed;   // videos in the manifest's list but not on disk

  bool Complete() const;
};

struct DatasetStatus {
  std::string name;
  std::filesystem::path root;
  bool present = false;
  std::vector<SplitStatus> splits;
  int checksums_checked = 0;
  std::vector<std::string> checksum_failures;  // "path: missing" or "path: sha256 differs"

  bool Complete() const;
  // e.g. "complete", "3/13 test videos", "absent".
  std::string Completeness() const;
  nlohmann::json ToJson() const;
  std::string Report() const;
};

DatasetStatus CheckDataset(const Manifest& manifest,
                           const std::filesystem::path& data_root,
                           const VerifyOptions& options = {});

// `lt3d data list`: every built-in manifest's status under data_root, in BuiltinManifests()'s
// order, counted by folders (check_entries off: no video is opened).
std::vector<DatasetStatus> ListDatasets(const std::filesystem::path& data_root);

struct ConvertOptions {
  std::filesystem::path out_dir;  // default: DATA_ROOT/lt3d_hdf5/<name>
  bool overwrite = false;
  bool show_progress = true;
};

struct ConvertResult {
  int converted = 0;
  int skipped = 0;  // already converted (complete HDF5 present)
  std::vector<std::filesystem::path> outputs;
  std::string Summary() const;
};

// Converts every video of a present track dataset into canonical HDF5 files
// (OUT/<split>/<video>.h5, written atomically, so a rerun resumes).
ConvertResult ConvertDataset(const Manifest& manifest,
                             const std::filesystem::path& data_root,
                             const ConvertOptions& options);

}  // namespace lt3d::data_manifest
