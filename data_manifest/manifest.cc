#include "data_manifest/manifest.h"

#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/progress.h"
#include "loaders/registry.h"

namespace lt3d::data_manifest {
namespace fs = std::filesystem;

// Defined in the generated manifests_embedded.cc: (file name, JSON text) of every manifest.
const std::vector<std::pair<std::string, std::string>>& EmbeddedManifestTexts();

namespace {

std::vector<std::string> StringList(const nlohmann::json& j, const std::string& key, const std::string& source) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  LT3D_CHECK_INPUT(j[key].is_array(), FormatError, "{}: '{}' must be a list of strings", source, key);
  for (const auto& v : j[key]) {
    LT3D_CHECK_INPUT(v.is_string(), FormatError, "{}: '{}' must be a list of strings", source, key);
    out.push_back(v.get<std::string>());
  }
  return out;
}

std::string RequiredString(const nlohmann::json& j, const std::string& key, const std::string& source) {
  LT3D_CHECK_INPUT(j.contains(key) && j[key].is_string(), FormatError, "{}: lacks string field '{}'", source, key);
  return j[key].get<std::string>();
}

// The videos of a split folder, by the manifest's entry kind (sorted names).
std::vector<std::string> ListEntries(const EntrySpec& entry, const fs::path& split_dir) {
  std::vector<std::string> names;
  if (entry.kind == "dataset") return {"."};
  std::error_code ec;
  for (const auto& it : fs::directory_iterator(split_dir, ec)) {
    const std::string name = it.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (entry.kind == "folder" && it.is_directory()) names.push_back(name);
    if (entry.kind == "file" && it.is_regular_file() && it.path().extension() == entry.extension) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// What a video folder lacks ("" when complete).
std::string MissingInEntry(const EntrySpec& entry, const fs::path& dir) {
  if (entry.kind == "file") return "";
  std::vector<std::string> missing;
  for (const auto& r : entry.required) {
    if (!fs::exists(dir / r)) missing.push_back(r);
  }
  for (const auto& alternatives : entry.required_any) {
    const bool any = std::any_of(alternatives.begin(), alternatives.end(),
                                 [&](const std::string& a) { return fs::exists(dir / a); });
    if (!any) missing.push_back(fmt::format("one of {}", fmt::join(alternatives, "/")));
  }
  return missing.empty() ? "" : fmt::format("lacks {}", fmt::join(missing, ", "));
}

}  // namespace

Manifest ParseManifest(const nlohmann::json& j, const std::string& source) {
  LT3D_CHECK_INPUT(j.is_object(), FormatError, "{}: a manifest must be a JSON object", source);
  Manifest m;
  m.name = RequiredString(j, "name", source);
  m.format = RequiredString(j, "format", source);
  m.root = RequiredString(j, "root", source);
  m.description = j.value("description", "");
  m.notes = j.value("notes", "");
  LT3D_CHECK_INPUT(j.contains("splits") && j["splits"].is_array() && !j["splits"].empty(), FormatError,
                   "{}: 'splits' must be a non-empty list", source);
  for (const auto& s : j["splits"]) {
    SplitSpec split;
    split.name = RequiredString(s, "name", source + " split");
    split.path = RequiredString(s, "path", source + " split " + split.name);
    if (s.contains("count") && !s["count"].is_null()) {
      LT3D_CHECK_INPUT(s["count"].is_number_integer() && s["count"].get<int>() >= 0, FormatError,
                       "{}: split '{}' count must be a non-negative integer or null", source, split.name);
      split.count = s["count"].get<int>();
    }
    m.splits.push_back(split);
  }
  LT3D_CHECK_INPUT(j.contains("entry") && j["entry"].is_object(), FormatError, "{}: lacks object 'entry'", source);
  const auto& e = j["entry"];
  m.entry.kind = e.value("kind", "folder");
  LT3D_CHECK_INPUT(m.entry.kind == "folder" || m.entry.kind == "file" || m.entry.kind == "dataset", FormatError,
                   "{}: entry kind '{}' is not folder, file or dataset", source, m.entry.kind);
  m.entry.required = StringList(e, "required", source + " entry");
  m.entry.optional = StringList(e, "optional", source + " entry");
  m.entry.extension = e.value("extension", "");
  LT3D_CHECK_INPUT(m.entry.kind != "file" || !m.entry.extension.empty(), FormatError,
                   "{}: entry kind 'file' needs an 'extension'", source);
  if (e.contains("required_any")) {
    LT3D_CHECK_INPUT(e["required_any"].is_array(), FormatError, "{}: 'required_any' must be a list of lists", source);
    for (const auto& alt : e["required_any"]) {
      LT3D_CHECK_INPUT(alt.is_array(), FormatError, "{}: 'required_any' must be a list of lists", source);
      std::vector<std::string> names;
      for (const auto& a : alt) names.push_back(a.get<std::string>());
      m.entry.required_any.push_back(names);
    }
  }
  if (j.contains("sequences")) {
    LT3D_CHECK_INPUT(j["sequences"].is_object(), FormatError, "{}: 'sequences' must map split -> names", source);
    for (const auto& [split, names] : j["sequences"].items()) {
      m.sequences.emplace_back(split, StringList(j["sequences"], split, source + " sequences"));
    }
  }
  if (j.contains("files")) {
    LT3D_CHECK_INPUT(j["files"].is_array(), FormatError, "{}: 'files' must be a list", source);
    for (const auto& f : j["files"]) {
      FileChecksum c{RequiredString(f, "path", source + " files"), RequiredString(f, "sha256", source + " files")};
      LT3D_CHECK_INPUT(c.sha256.size() == 64, FormatError, "{}: sha256 of '{}' must have 64 hex digits", source,
                       c.path);
      m.files.push_back(c);
    }
  }
  return m;
}

Manifest LoadManifestFile(const fs::path& path) {
  std::ifstream in(path);
  LT3D_CHECK_INPUT(in.good(), IoError, "{}: cannot open manifest", path.string());
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(fmt::format("{}: not valid JSON ({})", path.string(), e.what()));
  }
  return ParseManifest(j, path.string());
}

const std::vector<Manifest>& BuiltinManifests() {
  static const std::vector<Manifest> manifests = [] {
    std::vector<Manifest> out;
    for (const auto& [file, text] : EmbeddedManifestTexts()) {
      out.push_back(ParseManifest(nlohmann::json::parse(text), file));
    }
    std::sort(out.begin(), out.end(), [](const Manifest& a, const Manifest& b) { return a.name < b.name; });
    return out;
  }();
  return manifests;
}

const Manifest& FindManifest(const std::string& name) {
  std::vector<std::string> names;
  for (const auto& m : BuiltinManifests()) {
    if (m.name == name) return m;
    names.push_back(m.name);
  }
  throw InvalidArgument(fmt::format("unknown dataset '{}' (known: {})", name, fmt::join(names, ", ")));
}

std::string Sha256File(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  LT3D_CHECK_INPUT(in.good(), IoError, "{}: cannot open to hash", path.string());
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  LT3D_ASSERT(ctx && EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) == 1);
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    if (in.gcount() > 0) EVP_DigestUpdate(ctx.get(), buffer.data(), static_cast<size_t>(in.gcount()));
  }
  LT3D_CHECK_INPUT(in.eof(), IoError, "{}: read failed while hashing", path.string());
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), digest.data(), &len);
  std::string hex;
  for (unsigned int i = 0; i < len; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

bool SplitStatus::Complete() const {
  return present && incomplete.empty() && missing_listed.empty() && (!expected || found >= *expected);
}

bool DatasetStatus::Complete() const {
  if (!present || !checksum_failures.empty()) return false;
  return std::all_of(splits.begin(), splits.end(), [](const SplitStatus& s) { return s.Complete(); });
}

std::string DatasetStatus::Completeness() const {
  if (!present) return "absent";
  if (Complete()) return "complete";
  std::vector<std::string> parts;
  for (const auto& s : splits) {
    if (s.Complete()) continue;
    if (!s.present) {
      parts.push_back(fmt::format("{} missing", s.name));
    } else if (s.expected && s.found < *s.expected) {
      parts.push_back(fmt::format("{}/{} {}", s.found, *s.expected, s.name));
    } else {
      parts.push_back(fmt::format("{}: {} incomplete", s.name, s.incomplete.size() + s.missing_listed.size()));
    }
  }
  if (!checksum_failures.empty()) parts.push_back(fmt::format("{} checksum failures", checksum_failures.size()));
  return fmt::format("incomplete ({})", fmt::join(parts, ", "));
}

nlohmann::json DatasetStatus::ToJson() const {
  nlohmann::json j{{"name", name}, {"root", root.string()}, {"present", present},
                   {"complete", Complete()}, {"completeness", Completeness()},
                   {"checksums_checked", checksums_checked}, {"checksum_failures", checksum_failures}};
  j["splits"] = nlohmann::json::array();
  for (const auto& s : splits) {
    j["splits"].push_back({{"name", s.name},
                           {"path", s.path.string()},
                           {"present", s.present},
                           {"found", s.found},
                           {"expected", s.expected ? nlohmann::json(*s.expected) : nlohmann::json(nullptr)},
                           {"incomplete", s.incomplete},
                           {"missing_listed", s.missing_listed}});
  }
  return j;
}

std::string DatasetStatus::Report() const {
  std::string out = fmt::format("{} at {}: {}\n", name, root.string(), Completeness());
  for (const auto& s : splits) {
    out += fmt::format("  {:<22} {:>6} found, expected {:>6}{}\n", s.name, s.found,
                       s.expected ? std::to_string(*s.expected) : std::string("?"), s.present ? "" : " (folder absent)");
    for (const auto& line : s.incomplete) out += "    " + line + "\n";
    for (const auto& v : s.missing_listed) out += "    " + v + ": listed in the manifest, not on disk\n";
  }
  if (checksums_checked > 0) out += fmt::format("  checksums: {} checked\n", checksums_checked);
  for (const auto& f : checksum_failures) out += "    " + f + "\n";
  return out;
}

std::vector<DatasetStatus> ListDatasets(const fs::path& data_root) {
  VerifyOptions options;
  options.check_entries = false;
  std::vector<DatasetStatus> out;
  for (const auto& m : BuiltinManifests()) out.push_back(CheckDataset(m, data_root, options));
  return out;
}

DatasetStatus CheckDataset(const Manifest& manifest, const fs::path& data_root, const VerifyOptions& options) {
  DatasetStatus status;
  status.name = manifest.name;
  status.root = data_root / manifest.root;
  status.present = fs::is_directory(status.root);
  long work = 0;
  std::vector<std::vector<std::string>> entries(manifest.splits.size());
  for (size_t i = 0; i < manifest.splits.size(); ++i) {
    const auto& spec = manifest.splits[i];
    SplitStatus split;
    split.name = spec.name;
    split.path = status.root / spec.path;
    split.expected = spec.count;
    split.present = status.present && fs::is_directory(split.path);
    if (split.present) entries[i] = ListEntries(manifest.entry, split.path);
    split.found = static_cast<int>(entries[i].size());
    work += split.found;
    status.splits.push_back(split);
  }
  if (!status.present) return status;
  if (options.check_checksums) work += static_cast<long>(manifest.files.size());
  std::unique_ptr<Progress> progress;
  if (options.show_progress) progress = std::make_unique<Progress>("verify " + manifest.name, work);
  for (size_t i = 0; i < status.splits.size(); ++i) {
    auto& split = status.splits[i];
    for (const auto& name : entries[i]) {
      if (options.check_entries) {
        const std::string missing = MissingInEntry(manifest.entry, split.path / name);
        if (!missing.empty()) split.incomplete.push_back(name + ": " + missing);
      }
      if (progress) progress->Tick();
    }
    for (const auto& [listed_split, names] : manifest.sequences) {
      if (listed_split != split.name) continue;
      for (const auto& n : names) {
        if (!std::binary_search(entries[i].begin(), entries[i].end(), n)) split.missing_listed.push_back(n);
      }
    }
  }
  if (options.check_checksums) {
    for (const auto& f : manifest.files) {
      const fs::path path = status.root / f.path;
      if (!fs::exists(path)) {
        status.checksum_failures.push_back(f.path + ": missing");
      } else if (Sha256File(path) != f.sha256) {
        status.checksum_failures.push_back(f.path + ": sha256 differs");
      }
      ++status.checksums_checked;
      if (progress) progress->Tick();
    }
  }
  return status;
}

std::string ConvertResult::Summary() const {
  return fmt::format("converted {} videos, {} already converted", converted, skipped);
}

ConvertResult ConvertDataset(const Manifest& manifest, const fs::path& data_root, const ConvertOptions& options) {
  const fs::path root = data_root / manifest.root;
  LT3D_CHECK_INPUT(fs::is_directory(root), IoError, "dataset {}: {} does not exist", manifest.name, root.string());
  const fs::path out_dir = options.out_dir.empty() ? data_root / "lt3d_hdf5" / manifest.name : options.out_dir;
  const LoaderInfo& loader = FindLoader(manifest.format);
  ConvertResult result;
  for (const auto& split : manifest.splits) {
    const fs::path split_dir = root / split.path;
    if (!fs::is_directory(split_dir)) continue;
    if (loader.kind == DataKind::kSceneFlow) {
      // One HDF5 file per sample folder keeps memory bounded for the 19,640-sample HPL split.
      const auto names = ListEntries(manifest.entry, split_dir);
      std::unique_ptr<Progress> progress;
      if (options.show_progress) progress = std::make_unique<Progress>("convert " + split.name, names.size());
      for (const auto& name : names) {
        const fs::path out = out_dir / split.path / (name + ".h5");
        if (!options.overwrite && fs::exists(out) && IsLt3dHdf5(out)) {
          ++result.skipped;
        } else {
          DataSpec spec{manifest.format, split_dir / name, manifest.format + ":" + (split_dir / name).string()};
          WriteSceneFlowPairsHdf5(out, OpenSceneFlowPairs(spec));
          ++result.converted;
          result.outputs.push_back(out);
        }
        if (progress) progress->Tick();
      }
      continue;
    }
    DataSpec spec{manifest.format, split_dir, manifest.format + ":" + split_dir.string()};
    const auto names = ListSequences(spec);
    std::unique_ptr<Progress> progress;
    if (options.show_progress) progress = std::make_unique<Progress>("convert " + split.name, names.size());
    for (const auto& name : names) {
      const fs::path out = out_dir / (name + ".h5");
      if (!options.overwrite && fs::exists(out) && IsLt3dHdf5(out)) {
        ++result.skipped;
      } else {
        WriteSequenceHdf5(out, OpenSequence(spec, name));
        ++result.converted;
        result.outputs.push_back(out);
      }
      if (progress) progress->Tick();
    }
  }
  return result;
}

}  // namespace lt3d::data_manifest
