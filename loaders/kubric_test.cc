#include "loaders/kubric.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "synth/write_kubric.h"
#include "tests/round_trip_checks.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

template <typename E, typename Fn>
std::string ErrorOf(Fn&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  FAIL("expected an exception of the requested type");
  return "";
}

void Truncate(const fs::path& path, size_t keep) {
  const std::string bytes = ReadFileBytes(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(keep));
}

bool SameTracks(const TrackSet& a, const TrackSet& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  return a.num_tracks == b.num_tracks && same(a.xyz, b.xyz) && same(a.uv, b.uv) &&
         same(a.occluded, b.occluded) && same(a.valid, b.valid) &&
         same(a.query_frame, b.query_frame) && same(a.query_xyz, b.query_xyz) &&
         same(a.query_uv, b.query_uv);
}

synth::SynthOptions KubricScene(uint64_t seed) {
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.seed = seed;
  return options;
}

TEST_CASE("kubric_intrinsics_and_camera_conversion") {
  const Intrinsics k = KubricIntrinsics(35, 32, 256, 256);
  CHECK(k.fx == 280.0);
  CHECK(k.fy == 280.0);
  CHECK(k.cx == 127.5);  // raster W/2 = 128 is OpenCV 127.5
  CHECK(k.cy == 127.5);
  // Blender identity rotation: the camera looks along world -z with world +y up in the image.
  const Camera cam = KubricCamera(Eigen::Vector3d(1, 2, 10), Eigen::Quaterniond::Identity(), k);
  const Eigen::Vector3d ahead = cam.cam_from_world * Eigen::Vector3d(1, 2, 5);
  CHECK(ahead.isApprox(Eigen::Vector3d(0, 0, 5)));
  const Eigen::Vector3d up = cam.cam_from_world * Eigen::Vector3d(1, 3, 5);
  CHECK(up.y() == Approx(-1.0));  // world up is image up: negative y in OpenCV
  CHECK(cam.CentreInWorld().isApprox(Eigen::Vector3d(1, 2, 10)));

  cv::Mat distance(2, 2, CV_32FC1, cv::Scalar(10));
  distance.at<float>(1, 1) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat z = DistanceToPlanarDepth(distance, k);
  const double rx = (0 - 127.5) / 280, ry = (0 - 127.5) / 280;
  CHECK(z.at<float>(0, 0) == Approx(10 / std::sqrt(rx * rx + ry * ry + 1)));
  CHECK(std::isnan(z.at<float>(1, 1)));
}

std::string MinimalMetadata(const std::string& camera_positions) {
  return R"({"metadata": {"resolution": [4, 4], "num_frames": 2},
             "camera": {"focal_length": 35, "sensor_width": 32, "positions": )" +
         camera_positions + R"(, "quaternions": [[1, 0, 0, 0], [1, 0, 0, 0]]},
             "instances": [{"positions": [[0, 0, 0], [0, 0, 1]], "quaternions": [[1, 0, 0, 0], [0, 1, 0, 0]]}]})";
}

TEST_CASE("kubric_metadata_parse_and_errors") {
  const KubricMetadata meta =
      ParseKubricMetadata(MinimalMetadata("[[0, 0, 5], [0, 0, 6]]"), "metadata.json");
  CHECK(meta.width == 4);
  CHECK(meta.num_frames == 2);
  REQUIRE(meta.cameras.size() == 2);
  CHECK(meta.cameras[1].CentreInWorld().isApprox(Eigen::Vector3d(0, 0, 6)));
  REQUIRE(meta.instances.size() == 1);
  CHECK(meta.instances[0].world_from_object[1].translation.z() == 1.0);
  CHECK((meta.instances[0].world_from_object[1] * Eigen::Vector3d(0, 1, 0))
            .isApprox(Eigen::Vector3d(0, -1, 1)));

  CHECK_THAT(
      ErrorOf<FormatError>([] { ParseKubricMetadata(MinimalMetadata("[[0, 0, 5]]"), "m.json"); }),
      Contains("m.json") && Contains("camera.positions") && Contains("(2, 3)"));
  CHECK_THAT(ErrorOf<FormatError>([] { ParseKubricMetadata("{\"metadata\": {", "m.json"); }),
             Contains("m.json: not valid JSON"));
  CHECK_THAT(ErrorOf<FormatError>([] { ParseKubricMetadata("{\"metadata\": {}}", "m.json"); }),
             Contains("lacks 'metadata.resolution'"));
  std::string bad_quat = MinimalMetadata("[[0, 0, 5], [0, 0, 6]]");
  bad_quat.replace(bad_quat.find("[1, 0, 0, 0]"), 12, "[2, 0, 0, 0]");
  CHECK_THAT(ErrorOf<FormatError>([&] { ParseKubricMetadata(bad_quat, "m.json"); }),
             Contains("camera.quaternions[0]") && Contains("unit"));
}

// A static 8x8 clip seen from above: the plane z = 0, left half (u < 4) instance 0, right half
// background, normals +z. Instance 0 is still at frame 0, turned upside down at frame 1, far
// to the side at frame 2 and behind the camera at frame 3.
struct HandMade {
  KubricMetadata meta;
  std::vector<KubricFrameMaps> maps;
};

HandMade MakeHandMade() {
  HandMade h;
  h.meta.width = h.meta.height = 8;
  h.meta.num_frames = 4;
  const Intrinsics k = KubricIntrinsics(35, 32, 8, 8);
  KubricInstance inst;
  inst.world_from_object = {
      Rigid3(),
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), {0, 0, 0}),
      Rigid3(Eigen::Quaterniond::Identity(), {100, 0, 0}),
      Rigid3(Eigen::Quaterniond::Identity(), {0, 0, 20})};
  h.meta.instances = {inst};
  for (int t = 0; t < 4; ++t) {
    h.meta.cameras.push_back(KubricCamera({0, 0, 10}, Eigen::Quaterniond::Identity(), k));
    KubricFrameMaps m;
    m.distance.create(8, 8, CV_32FC1);
    m.segmentation.create(8, 8, CV_32SC1);
    m.normals.create(8, 8, CV_32FC3);
    for (int v = 0; v < 8; ++v) {
      for (int u = 0; u < 8; ++u) {
        const double rx = (u - k.cx) / k.fx, ry = (v - k.cy) / k.fy;
        m.distance.at<float>(v, u) = static_cast<float>(10 * std::sqrt(rx * rx + ry * ry + 1));
        m.segmentation.at<int32_t>(v, u) = u < 4 ? 1 : 0;
        m.normals.at<cv::Vec3f>(v, u) = cv::Vec3f(0, 0, 1);
      }
    }
    h.maps.push_back(m);
  }
  return h;
}

TEST_CASE("kubric_track_sampling_quota_and_occlusion_rules") {
  const HandMade h = MakeHandMade();
  KubricOptions options;
  // 4 * 8 * 8 = 256 grid points, 128 per segment: each takes at most round(12.8) = 13 tracks.
  options.sampling_stride = 1;
  const TrackSet tracks = SampleKubricTracks(h.meta, h.maps, options);
  REQUIRE(tracks.Validate().empty());
  REQUIRE(tracks.num_tracks == 26);
  int on_object = 0, object_from_frame0 = 0;
  for (int i = 0; i < tracks.num_tracks; ++i) {
    const bool object = tracks.query_uv[2 * i] < 4;
    on_object += object ? 1 : 0;
    CHECK_FALSE(tracks.Occluded(i, tracks.query_frame[i]));
    if (!object) {
      for (int t = 0; t < 4; ++t) {  // static background: visible everywhere, not moving
        CHECK_FALSE(tracks.Occluded(i, t));
        CHECK((tracks.Xyz(i, t) - tracks.Xyz(i, 0)).norm() == 0.f);
      }
    } else if (tracks.query_frame[i] == 0) {
      ++object_from_frame0;
      CHECK(tracks.Valid(i, 1));
      CHECK(tracks.Occluded(i, 1));     // the surface faces away from the camera
      CHECK_FALSE(tracks.Valid(i, 2));  // out of the frame
      CHECK(tracks.Occluded(i, 2));
      CHECK_FALSE(tracks.Valid(i, 3));  // behind the camera
      CHECK(tracks.Occluded(i, 3));
      CHECK(tracks.Xyz(i, 3).z() == Approx(20.f));
    }
  }
  CHECK(on_object == 13);
  CHECK(object_from_frame0 > 0);
  std::set<int> frames(tracks.query_frame.begin(), tracks.query_frame.end());
  CHECK(frames.size() == 4);

  // Same seed: same bits, on any thread count; another seed: another sample.
  SetNumThreads(1);
  const TrackSet one_thread = SampleKubricTracks(h.meta, h.maps, options);
  SetNumThreads(0);
  CHECK(SameTracks(tracks, one_thread));
  options.seed = 9;
  CHECK_FALSE(SameTracks(tracks, SampleKubricTracks(h.meta, h.maps, options)));

  // A depth map nearer than 0.99 x the point's distance occludes it; a foreign segment id too.
  HandMade blocked = MakeHandMade();
  blocked.maps[2].distance.setTo(1.f);
  blocked.maps[3].segmentation.setTo(1);
  options.seed = 0;
  const TrackSet b = SampleKubricTracks(blocked.meta, blocked.maps, options);
  for (int i = 0; i < b.num_tracks; ++i) {
    if (b.query_uv[2 * i] >= 4 && b.query_frame[i] < 2) {
      CHECK(b.Valid(i, 2));
      CHECK(b.Occluded(i, 2));
      CHECK(b.Occluded(i, 3));
    }
  }

  // Normals facing away at the query frame: TAP-Vid trusts the pixel over the mesh and skips the
  // normal test for such points (and never tests background points).
  HandMade flipped = MakeHandMade();
  flipped.maps[0].normals.setTo(cv::Scalar(0, 0, -1));
  flipped.meta.instances[0].world_from_object[1] = Rigid3();
  const TrackSet f = SampleKubricTracks(flipped.meta, flipped.maps, options);
  int checked = 0;
  for (int i = 0; i < f.num_tracks; ++i) {
    if (f.query_frame[i] != 0) continue;
    CHECK_FALSE(f.Occluded(i, 0));
    CHECK_FALSE(f.Occluded(i, 1));
    ++checked;
  }
  CHECK(checked > 0);

  HandMade wrong = MakeHandMade();
  wrong.maps[1].segmentation.at<int32_t>(0, 0) = 5;
  CHECK_THAT(ErrorOf<InvalidArgument>([&] { SampleKubricTracks(wrong.meta, wrong.maps, options); }),
             Contains("segmentation id 5"));
}

TEST_CASE("kubric_writer_round_trip") {
  const synth::SynthScene scene(KubricScene(3));
  const fs::path root = test::ScratchDir("kubric_writer");
  const fs::path dir = root / "movi_seed3";
  synth::WriteKubric(scene, dir);
  REQUIRE(ListKubricSequences(root) == std::vector<std::string>{dir.string()});
  REQUIRE(ListKubricSequences(dir) == std::vector<std::string>{dir.string()});

  // The palette segmentation is an ordinary PNG to other readers too.
  CHECK(ReadImage8(dir / "segmentation_00000.png").size() == cv::Size(256, 256));

  const Sequence seq = LoadKubricSequence(dir);
  REQUIRE(seq.Validate().empty());
  CHECK(seq.name == "movi_seed3");
  CHECK(seq.source_format == "kubric");
  CHECK(seq.query_mode == QueryMode::kStrided);
  REQUIRE(seq.NumFrames() == 24);
  CHECK(seq.width == 256);
  test::CheckKubricRoundTrip(scene, seq, dir, {0, 13, 23});
  // 256 queries spread over the clip.
  const TrackSet& tracks = *seq.gt;
  REQUIRE(tracks.num_tracks == 256);
  CHECK(std::set<int>(tracks.query_frame.begin(), tracks.query_frame.end()).size() >= 5);

  KubricOptions same;
  CHECK(SameTracks(tracks, *LoadKubricSequence(dir, same).gt));
  same.seed = 1;
  CHECK_FALSE(SameTracks(tracks, *LoadKubricSequence(dir, same).gt));
  same.compute_tracks = false;
  CHECK_FALSE(LoadKubricSequence(dir, same).gt.has_value());
}

synth::SynthOptions TinyScene() {
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.seed = 11;
  options.num_frames = 3;
  options.width = options.height = 32;
  options.num_tracks = 16;
  return options;
}

TEST_CASE("kubric_writer_from_sequence_without_flow") {
  const synth::SynthOptions options = TinyScene();
  const Sequence gt = synth::GenerateSequence(options);
  const fs::path dir = test::ScratchDir("kubric_seq") / "clip";
  synth::WriteKubric(gt, synth::KubricInstancesOf(synth::SynthScene(options)), dir);
  const Sequence seq = LoadKubricSequence(dir);
  REQUIRE(seq.NumFrames() == 3);
  CHECK(cv::norm(seq.Frame(2).mask, gt.Frame(2).mask, cv::NORM_INF) == 0);
  CHECK_FALSE(fs::exists(dir / "forward_flow_00000.png"));
  CHECK_THAT(ErrorOf<IoError>([&] { ReadKubricFlow(dir, 0, true); }), Contains("data_ranges.json"));
  const nlohmann::json meta = nlohmann::json::parse(ReadFileBytes(dir / "metadata.json"));
  CHECK(meta["camera"]["focal_length"].get<double>() == Approx(35.0));
  CHECK(meta["instances"][0]["bboxes_3d"].size() == 3);
  CHECK(meta["instances"][0]["bboxes_3d"][0].size() == 8);

  // Intrinsics Kubric cannot express are rejected, and nothing is left behind.
  Sequence off_centre = gt;
  for (Camera& c : off_centre.cameras) c.intrinsics.cx += 3;
  const fs::path bad = dir.parent_path() / "bad";
  CHECK_THAT(ErrorOf<InvalidArgument>([&] { synth::WriteKubric(off_centre, {}, bad); }),
             Contains("principal point"));
  CHECK_FALSE(fs::exists(bad));
  for (const auto& entry : fs::directory_iterator(dir.parent_path()))
    CHECK(entry.path().filename() == "clip");
}

TEST_CASE("kubric_corrupt_files") {
  const fs::path root = test::ScratchDir("kubric_corrupt");
  const fs::path dir = root / "clip";
  synth::WriteKubric(synth::SynthScene(TinyScene()), dir);
  REQUIRE(LoadKubricSequence(dir).gt.has_value());

  const fs::path seg = dir / "segmentation_00001.png";
  const std::string seg_bytes = ReadFileBytes(seg);
  Truncate(seg, seg_bytes.size() / 2);
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadKubricSequence(dir); }), Contains(seg.string()));
  KubricOptions lazy;
  lazy.compute_tracks = false;
  const Sequence seq = LoadKubricSequence(dir, lazy);  // frames are read on demand
  CHECK_THAT(ErrorOf<FormatError>([&] { seq.Frame(1); }), Contains(seg.string()));
  WriteFileAtomic(seg, seg_bytes);

  const fs::path depth = dir / "depth_00002.tiff";
  Truncate(depth, 100);
  CHECK_THAT(ErrorOf<Error>([&] { LoadKubricSequence(dir); }), Contains(depth.string()));
  fs::remove(depth);
  CHECK_THAT(ErrorOf<IoError>([&] { LoadKubricSequence(dir); }), Contains(depth.string()));

  const fs::path flow = dir / "forward_flow_00000.png";
  Truncate(flow, 60);
  CHECK_THAT(ErrorOf<Error>([&] { ReadKubricFlow(dir, 0, true); }), Contains(flow.string()));

  const fs::path meta = dir / "metadata.json";
  Truncate(meta, ReadFileBytes(meta).size() / 2);
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadKubricSequence(dir); }),
             Contains(meta.string()) && Contains("JSON"));
  fs::remove(meta);
  CHECK_THAT(ErrorOf<IoError>([&] { LoadKubricSequence(dir); }),
             Contains("missing") && Contains("metadata.json"));
  CHECK(ListKubricSequences(root).empty());
  CHECK_THAT(ErrorOf<IoError>([&] { ListKubricSequences(root / "nope"); }),
             Contains("not a folder"));
}

}  // namespace
}  // namespace lt3d
