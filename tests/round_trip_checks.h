// The checks of a dataset-format round trip: what a loader returns for data a synth/ writer wrote,
// against the generator's ground truth, to the precision of the format. Shared by the writers'
// tests in loaders/ and the end-to-end test of `lt3d synth --format` (tests/synth_cli_test.cc), so
// both hold the formats to the same tolerances.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/atomic_file.h"
#include "core/sequence.h"
#include "loaders/kubric.h"
#include "synth/scene.h"

namespace lt3d::test {

// float16 keeps 11 significant bits: round-to-nearest is within 2^-11 relative.
inline bool WithinHalf(float expected, float actual) {
  return std::abs(expected - actual) <= std::abs(expected) * (1.0f / 2048) + 1e-7f;
}

// Mean absolute difference of two colour images, per channel value.
inline double MeanAbsColourDiff(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / a.total() / a.channels();
}

// PointOdyssey: anno.npz in float16, JPEG colours at quality 95, depth PNG truncated to
// 1000 / 65535 m steps, 16-bit masks exact. `frames` are the frames whose images are compared.
inline void CheckPointOdysseyRoundTrip(const Sequence& gt,
                                       const Sequence& loaded,
                                       const std::vector<int>& frames) {
  REQUIRE(loaded.NumFrames() == gt.NumFrames());
  for (int t = 0; t < gt.NumFrames(); ++t) {
    const Intrinsics& a = gt.cameras[t].intrinsics;
    const Intrinsics& b = loaded.cameras[t].intrinsics;
    CHECK(WithinHalf(a.fx, b.fx));
    CHECK(WithinHalf(a.cy, b.cy));
    CHECK((gt.cameras[t].cam_from_world.Matrix() - loaded.cameras[t].cam_from_world.Matrix())
              .cwiseAbs()
              .maxCoeff() < 0.01);
  }

  REQUIRE(loaded.gt.has_value());
  const TrackSet& a = *gt.gt;
  const TrackSet& b = *loaded.gt;
  REQUIRE(b.num_tracks == a.num_tracks);
  REQUIRE(b.num_frames == a.num_frames);
  for (int i = 0; i < a.num_tracks; ++i) {
    for (int t = 0; t < a.num_frames; ++t) {
      CHECK(b.Valid(i, t) == a.Valid(i, t));
      CHECK(b.Occluded(i, t) == (a.Occluded(i, t) || !a.Valid(i, t)));
      for (int k = 0; k < 3; ++k) CHECK(WithinHalf(a.Xyz(i, t)[k], b.Xyz(i, t)[k]));
      for (int k = 0; k < 2; ++k) CHECK(WithinHalf(a.Uv(i, t)[k], b.Uv(i, t)[k]));
    }
    if (a.query_frame[i] == 0) CHECK(b.query_frame[i] == 0);
  }

  for (int t : frames) {
    const FrameData original = gt.Frame(t);
    const FrameData frame = loaded.Frame(t);
    REQUIRE(frame.rgb.type() == CV_8UC3);
    REQUIRE(frame.depth.type() == CV_32FC1);
    // JPEG at quality 95: colours agree to a few levels on average.
    CHECK(MeanAbsColourDiff(original.rgb, frame.rgb) < 4.0);
    // 16-bit PNG depth: truncation loses less than one 15.3 mm step.
    double max_err = 0;
    int with_depth = 0;
    for (int y = 0; y < frame.depth.rows; ++y) {
      for (int x = 0; x < frame.depth.cols; ++x) {
        const float d = original.depth.at<float>(y, x);
        if (!(std::isfinite(d) && d > 0 && d < 1000)) continue;
        const double err = d - frame.depth.at<float>(y, x);
        CHECK(err >= -1e-4);
        max_err = std::max(max_err, std::abs(err));
        ++with_depth;
      }
    }
    CHECK(with_depth > 0);
    CHECK(max_err < 0.016);
    if (!original.mask.empty()) {
      REQUIRE(frame.mask.type() == CV_32SC1);
      CHECK(cv::countNonZero(original.mask != frame.mask) == 0);
    }
  }
}

// LSFOdyssey: float32 tracks (z re-derived in each camera), float16 depth, mp4v colours.
inline void CheckLsfOdysseyRoundTrip(const Sequence& gt,
                                     const Sequence& loaded,
                                     const std::vector<int>& frames) {
  REQUIRE(loaded.NumFrames() == gt.NumFrames());
  REQUIRE(loaded.gt.has_value());
  const TrackSet& a = *gt.gt;
  const TrackSet& b = *loaded.gt;
  REQUIRE(b.num_tracks == a.num_tracks);
  for (int i = 0; i < a.num_tracks; ++i) {
    for (int t = 0; t < a.num_frames; ++t) {
      CHECK(b.Valid(i, t) == a.Valid(i, t));
      CHECK(b.Occluded(i, t) == (a.Occluded(i, t) || !a.Valid(i, t)));
      if (!a.Valid(i, t)) continue;
      CHECK((b.Xyz(i, t) - a.Xyz(i, t)).norm() < 1e-4f * (1 + a.Xyz(i, t).norm()));
      CHECK((b.Uv(i, t) - a.Uv(i, t)).norm() < 1e-6f);
    }
  }
  for (int t : frames) {
    const FrameData original = gt.Frame(t);
    const FrameData frame = loaded.Frame(t);
    // mp4v is lossy: colours agree on average to within a few levels.
    CHECK(MeanAbsColourDiff(original.rgb, frame.rgb) < 12.0);
    for (int y = 0; y < frame.depth.rows; y += 3) {
      for (int x = 0; x < frame.depth.cols; x += 3) {
        const float d = original.depth.at<float>(y, x);
        if (d > 0 && std::isfinite(d)) CHECK(std::abs(frame.depth.at<float>(y, x) - d) <= d / 1024);
      }
    }
  }
}

// TAPVid-3D with extrinsics_w2c: float64 tracks in each camera, one camera model, JPEG frames,
// no depth. A point is valid wherever it is in front of the camera (the format has no image
// bounds), and its uv is re-projected.
inline void CheckTapVid3dRoundTrip(const Sequence& gt,
                                   const Sequence& loaded,
                                   const std::vector<int>& frames) {
  REQUIRE(loaded.NumFrames() == gt.NumFrames());
  CHECK(loaded.width == gt.width);
  CHECK(loaded.height == gt.height);
  for (int t = 0; t < gt.NumFrames(); ++t) {
    CHECK((loaded.cameras[t].cam_from_world.Matrix() - gt.cameras[t].cam_from_world.Matrix())
              .cwiseAbs()
              .maxCoeff() < 1e-9);
    CHECK(loaded.cameras[t].intrinsics.fx == gt.cameras[t].intrinsics.fx);
  }
  REQUIRE(loaded.gt.has_value());
  const TrackSet& a = *gt.gt;
  const TrackSet& b = *loaded.gt;
  REQUIRE(b.num_tracks == a.num_tracks);  // every synthetic track has a visible query
  for (int i = 0; i < a.num_tracks; ++i) {
    CHECK(b.query_frame[i] == a.query_frame[i]);
    CHECK((Eigen::Vector2f(&b.query_uv[2 * i]) - Eigen::Vector2f(&a.query_uv[2 * i])).norm() <
          1e-6f);
    CHECK((Eigen::Vector3f(&b.query_xyz[3 * i]) - Eigen::Vector3f(&a.query_xyz[3 * i])).norm() <
          1e-4f);
    for (int t = 0; t < a.num_frames; ++t) {
      const bool in_front = (gt.cameras[t].cam_from_world * a.Xyz(i, t).cast<double>()).z() > 0;
      CHECK(b.Valid(i, t) == in_front);
      CHECK(b.Occluded(i, t) == (a.Occluded(i, t) || !a.Valid(i, t)));
      if (!in_front) continue;
      CHECK((b.Xyz(i, t) - a.Xyz(i, t)).norm() < 1e-4f);
      // uv is re-projected: equal to the generator's uv wherever that was valid.
      if (a.Valid(i, t)) CHECK((b.Uv(i, t) - a.Uv(i, t)).norm() < 1e-3f);
    }
  }
  for (int t : frames) {
    const FrameData original = gt.Frame(t);
    const FrameData frame = loaded.Frame(t);
    CHECK(frame.depth.empty());
    CHECK(MeanAbsColourDiff(original.rgb, frame.rgb) < 4.0);
  }
}

// Kubric, written from `scene` into `dir`: lossless PNG colours and segmentation, float32
// distance depth, 16-bit normals and flows (one step of the clip's range), and TAP-Vid tracks
// derived on load that follow the generator's surface points. `frames` are compared as images.
inline void CheckKubricRoundTrip(const synth::SynthScene& scene,
                                 const Sequence& seq,
                                 const std::filesystem::path& dir,
                                 const std::vector<int>& frames) {
  const int T = scene.NumFrames(), W = scene.Options().width, H = scene.Options().height;
  REQUIRE(seq.NumFrames() == T);
  CHECK(seq.width == W);
  CHECK(seq.height == H);
  for (int t = 0; t < T; ++t) {
    const Camera& gt = scene.Cameras()[t];
    const Camera& cam = seq.cameras[t];
    CHECK(cam.intrinsics.fx == Approx(gt.intrinsics.fx).epsilon(1e-12));
    CHECK(cam.intrinsics.cx == gt.intrinsics.cx);
    CHECK(cam.cam_from_world.Matrix().isApprox(gt.cam_from_world.Matrix(), 1e-9));
  }

  const nlohmann::json ranges = nlohmann::json::parse(ReadFileBytes(dir / "data_ranges.json"));
  for (int t : frames) {
    std::vector<synth::SurfacePoint> surface;
    const FrameData gt = scene.Render(t, &surface);
    const FrameData f = seq.Frame(t);
    CHECK(cv::norm(f.rgb, gt.rgb, cv::NORM_INF) == 0);
    CHECK(cv::norm(f.mask, gt.mask, cv::NORM_INF) == 0);
    cv::Mat rel;
    cv::absdiff(f.depth, gt.depth, rel);
    cv::divide(rel, gt.depth, rel);
    CHECK(cv::norm(rel, cv::NORM_INF) < 1e-6);  // float32 distance, then back to z
    CHECK(cv::norm(f.normals, gt.normals, cv::NORM_INF) < 1e-4);  // 16-bit quantisation

    // Forward flow to the format's precision: one 16-bit step of the clip's range.
    if (t == T - 1) continue;
    const cv::Mat flow = ReadKubricFlow(dir, t, true);
    const double step = (ranges["forward_flow"]["max"].get<double>() -
                         ranges["forward_flow"]["min"].get<double>()) /
                        65535;
    double max_err = 0;
    const Camera& next = scene.Cameras()[t + 1];
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) {
        const synth::SurfacePoint& p = surface[v * W + u];
        const Eigen::Vector3d x_in_cam = next.cam_from_world * scene.PointInWorld(p, t + 1);
        if (p.instance < 0 || x_in_cam.z() <= 0) continue;
        const Eigen::Vector2d uv = next.intrinsics.Project(x_in_cam);
        const cv::Vec2f fl = flow.at<cv::Vec2f>(v, u);
        max_err =
            std::max({max_err, std::abs(fl[0] - (uv.x() - u)), std::abs(fl[1] - (uv.y() - v))});
      }
    }
    CHECK(max_err <= 0.5 * step + 1e-4);
  }

  // GT tracks: each visible at its query frame, following the generator's surface points
  // (background and rigid objects; blobs deform, Kubric cannot say so).
  REQUIRE(seq.gt.has_value());
  const TrackSet& tracks = *seq.gt;
  REQUIRE(tracks.num_tracks > 0);
  double max_err = 0;
  int compared = 0, valid_agree = 0, valid_total = 0, occ_agree = 0, occ_total = 0;
  for (int i = 0; i < tracks.num_tracks; ++i) {
    const int qt = tracks.query_frame[i];
    CHECK_FALSE(tracks.Occluded(i, qt));
    const synth::SurfaceHit hit = scene.CastPixel(
        qt, static_cast<int>(tracks.query_uv[2 * i]), static_cast<int>(tracks.query_uv[2 * i + 1]));
    REQUIRE(hit.hit);
    if (hit.point.instance > 0 && !scene.Object(hit.point.instance - 1).IsRigid()) continue;
    ++compared;
    for (int t = 0; t < T; ++t) {
      max_err = std::max(
          max_err, (tracks.Xyz(i, t).cast<double>() - scene.PointInWorld(hit.point, t)).norm());
      const synth::PointObservation obs = scene.Observe(hit.point, t);
      ++valid_total;
      valid_agree += obs.valid == tracks.Valid(i, t) ? 1 : 0;
      if (obs.valid && tracks.Valid(i, t)) {
        ++occ_total;
        occ_agree += obs.occluded == tracks.Occluded(i, t) ? 1 : 0;
      }
    }
  }
  INFO("tracks compared " << compared << " / " << tracks.num_tracks << ", max xyz error " << max_err
                          << " m, valid agreement " << valid_agree << " / " << valid_total
                          << ", occlusion agreement " << occ_agree << " / " << occ_total);
  CHECK(compared > 0.78 * tracks.num_tracks);
  CHECK(max_err < 1e-4);
  CHECK(valid_agree >= 0.999 * valid_total);  // both: in front and inside the image
  // TAP-Vid's 4-pixel rule and the generator's nearest-pixel rule differ only at silhouettes.
  CHECK(occ_agree >= 0.95 * occ_total);
}

// FlyingThings3D release written from `scene` (release camera, frames from 0006), converted to
// pairs by the loader with `max_depth_m`: pc1 holds every pixel with a surface visible at t + 1
// and nearer than max_depth_m in both frames, and pc1 / pc2 = pc1 + flow sit on the generator's
// surface points to float32 PFM precision.
inline void CheckFlyingThingsRoundTrip(const synth::SynthScene& scene,
                                       const std::vector<SceneFlowPair>& pairs,
                                       double max_depth_m) {
  REQUIRE(static_cast<int>(pairs.size()) == scene.NumFrames() - 1);
  for (size_t t = 0; t < pairs.size(); ++t) {
    const SceneFlowPair& pair = pairs[t];
    const int frame = static_cast<int>(t);
    std::vector<synth::SurfacePoint> surface;
    scene.Render(frame, &surface);
    int expected = 0;
    for (size_t k = 0; k < surface.size(); ++k) {
      const synth::SurfacePoint& p = surface[k];
      if (p.instance < 0) continue;
      const synth::PointObservation next = scene.Observe(p, frame + 1);
      const double z1 = (scene.Cameras()[t].cam_from_world * scene.PointInWorld(p, frame)).z();
      expected += (!next.occluded && z1 < max_depth_m && next.x_in_cam.z() < max_depth_m) ? 1 : 0;
    }
    REQUIRE(pair.pc1.rows() == expected);
    double max_err1 = 0, max_err2 = 0;
    for (Eigen::Index i = 0; i < pair.pc1.rows(); ++i) {
      const Eigen::Vector3d x1 = pair.pc1.row(i).transpose().cast<double>();
      const int u = static_cast<int>(std::lround(x1.x() / x1.z() * 1050 + 479.5));
      const int v = static_cast<int>(std::lround(x1.y() / x1.z() * 1050 + 269.5));
      const synth::SurfaceHit hit = scene.CastPixel(frame, u, v);
      REQUIRE(hit.hit);
      const Eigen::Vector3d gt1 = scene.Cameras()[t].cam_from_world * hit.x_in_world;
      const Eigen::Vector3d gt2 = scene.Observe(hit.point, frame + 1).x_in_cam;
      max_err1 = std::max(max_err1, (x1 - gt1).norm() / gt1.z());
      max_err2 =
          std::max(max_err2, (pair.pc2.row(i).transpose().cast<double>() - gt2).norm() / gt2.z());
    }
    // float32 PFM precision: relative errors of a few 1e-7.
    CHECK(max_err1 < 2e-6);
    CHECK(max_err2 < 2e-6);
  }
}

// HPLFlowNet pairs written from `gt`: the valid pc1 points nearer than 35 m in both clouds, in
// order, pc1 exact (the axis flip is exact) and the flow to float32 rounding of pc2 - pc1.
inline void CheckFlyingThingsHplRoundTrip(const std::vector<SceneFlowPair>& gt,
                                          const std::vector<SceneFlowPair>& loaded) {
  REQUIRE(loaded.size() == gt.size());
  for (size_t k = 0; k < gt.size(); ++k) {
    Eigen::Index j = 0;
    for (Eigen::Index i = 0; i < gt[k].pc1.rows(); ++i) {
      const Eigen::Vector3f a = gt[k].pc1.row(i).transpose();
      const Eigen::Vector3f b = a + Eigen::Vector3f(gt[k].flow.row(i).transpose());
      if (!(gt[k].valid.empty() || gt[k].valid[i]) || !(a.z() < 35 && b.z() < 35)) continue;
      REQUIRE(j < loaded[k].pc1.rows());
      CHECK(Eigen::Vector3f(loaded[k].pc1.row(j).transpose()) == a);
      CHECK((Eigen::Vector3f(loaded[k].flow.row(j).transpose()) -
             Eigen::Vector3f(gt[k].flow.row(i).transpose()))
                .cwiseAbs()
                .maxCoeff() < 1e-5f);
      ++j;
    }
    CHECK(j == loaded[k].pc1.rows());
    CHECK(j > 1000);
  }
}

}  // namespace lt3d::test
