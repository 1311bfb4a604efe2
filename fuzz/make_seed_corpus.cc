// Writes the seed corpora of the fuzz targets: small valid files produced by the project's own
// writers, one folder per target under OUT_DIR (fuzz_npy/, fuzz_npz/, ...). Seeds are kept tiny
// (a few frames of 32x24; FlyingThings3D needs its 960x540 camera) so that libFuzzer mutates structure rather than pixel data.
//
// Usage: lt3d_make_seed_corpus OUT_DIR
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/flo.h"
#include "core/npy.h"
#include "core/npz.h"
#include "core/pfm.h"
#include "synth/options.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "synth/write_flyingthings.h"
#include "synth/write_kubric.h"
#include "synth/write_tapvid3d.h"

namespace fs = std::filesystem;

namespace {

lt3d::synth::SynthOptions TinyOptions(const std::string& preset, int frames) {
  lt3d::synth::SynthOptions options = lt3d::synth::ParsePreset(preset);
  options.seed = 3;
  options.num_frames = frames;
  if (preset != "flyingthings") {  // the FlyingThings3D writer needs the release's camera
    options.width = 32;
    options.height = 24;
    options.focal_per_width = 1.0;
  }
  options.min_objects = 1;
  options.max_objects = 2;
  options.num_tracks = 4;
  options.flow_points = 64;
  options.render_normals = false;
  return options;
}

void WriteCorpus(const fs::path& out) {
  const fs::path tmp = out / "_work";
  for (const char* target : {"fuzz_npy", "fuzz_npz", "fuzz_pfm", "fuzz_flo", "fuzz_kubric_metadata",
                             "fuzz_flyingthings_camera", "fuzz_tapvid3d", "fuzz_prediction_hdf5"}) {
    fs::create_directories(out / target);
  }
  fs::create_directories(tmp);

  // npy: one file per dtype family and rank.
  const std::vector<float> f = {0.5f, -1.0f, 2.0f, 3.25f, 0.0f, 1e-3f};
  const std::vector<int64_t> i = {1, -2, 3, 4, 5, 6};
  const std::vector<uint8_t> b = {1, 0, 1, 1, 0, 0};
  const std::vector<std::pair<std::string, lt3d::NpyArray>> arrays = {
      {"f4", lt3d::NpyArray::FromFloat({2, 3}, f.data())},
      {"f2", lt3d::NpyArray::FromFloatAsHalf({3, 2}, f.data())},
      {"i8", lt3d::NpyArray::FromInt64({6}, i.data())},
      {"b1", lt3d::NpyArray::FromBool({1, 2, 3}, b.data())},
      {"u1", lt3d::NpyArray::FromUInt8({}, b.data())},
      {"S", lt3d::NpyArray::FromBytes({"abc", "de"})},
  };
  for (const auto& [name, array] : arrays) lt3d::WriteNpy(out / "fuzz_npy" / (name + ".npy"), array);
  lt3d::WriteNpz(out / "fuzz_npz" / "stored.npz", arrays, false);
  lt3d::WriteNpz(out / "fuzz_npz" / "deflated.npz", arrays, true);

  // PFM: 1 and 3 channels, both byte orders; .flo.
  cv::Mat gray(3, 4, CV_32FC1), color(2, 3, CV_32FC3), flow(3, 2, CV_32FC2);
  cv::randu(gray, -5, 5);
  cv::randu(color, -5, 5);
  cv::randu(flow, -5, 5);
  lt3d::WritePfm(out / "fuzz_pfm" / "gray_le.pfm", gray, true);
  lt3d::WritePfm(out / "fuzz_pfm" / "gray_be.pfm", gray, false);
  lt3d::WritePfm(out / "fuzz_pfm" / "color_le.pfm", color, true);
  lt3d::WriteFlo(out / "fuzz_flo" / "flow.flo", flow);

  // Kubric metadata.json and FlyingThings camera_data.txt from the synthetic writers.
  const lt3d::synth::SynthScene kubric_scene(TinyOptions("kubric", 3));
  lt3d::synth::WriteKubric(kubric_scene, tmp / "kubric");
  fs::copy_file(tmp / "kubric" / "metadata.json", out / "fuzz_kubric_metadata" / "metadata.json",
                fs::copy_options::overwrite_existing);
  const lt3d::synth::SynthScene flyingthings_scene(TinyOptions("flyingthings", 2));
  lt3d::synth::WriteFlyingThings(flyingthings_scene, tmp / "flyingthings");
  for (const auto& entry : fs::recursive_directory_iterator(tmp / "flyingthings")) {
    if (entry.path().filename() == "camera_data.txt") {
      fs::copy_file(entry.path(), out / "fuzz_flyingthings_camera" / "camera_data.txt",
                    fs::copy_options::overwrite_existing);
    }
  }

  // TAPVid-3D npz of a tiny sequence.
  const lt3d::Sequence seq = lt3d::synth::GenerateSequence(TinyOptions("kubric", 2));
  lt3d::synth::WriteTapVid3d(seq, out / "fuzz_tapvid3d" / "pstudio_seed.npz");

  // fuzz_prediction_hdf5 decodes its input into the choices of the HDF5 file it writes. The
  // empty input (which libFuzzer always runs) is the valid layout; all-0xff bytes take the last
  // option of every choice.
  lt3d::WriteFileAtomic(out / "fuzz_prediction_hdf5" / "last_choices", std::string(512, '\xff'));

  fs::remove_all(tmp);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    WriteCorpus(argv[1]);
  } catch (const lt3d::Error& e) {
    std::fprintf(stderr, "lt3d_make_seed_corpus: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
