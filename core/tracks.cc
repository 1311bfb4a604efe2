#include "core/tracks.h"

#include <fmt/format.h>

namespace lt3d {

void TrackSet::Resize(int n, int t) {
  num_tracks = n;
  num_frames = t;
  const size_t nt = static_cast<size_t>(n) * t;
  xyz.assign(nt * 3, 0.f);
  uv.assign(nt * 2, 0.f);
  occluded.assign(nt, 0);
  valid.assign(nt, 1);
  query_frame.assign(n, 0);
  query_xyz.assign(static_cast<size_t>(n) * 3, 0.f);
  query_uv.assign(static_cast<size_t>(n) * 2, 0.f);
}

void TrackSet::SetQueriesToFirstVisible() {
  for (int i = 0; i < num_tracks; ++i) {
    query_frame[i] = -1;
    for (int t = 0; t < num_frames; ++t) {
      if (Valid(i, t) && !Occluded(i, t)) {
        query_frame[i] = t;
        for (int k = 0; k < 3; ++k) query_xyz[3 * i + k] = xyz[3 * Index(i, t) + k];
        for (int k = 0; k < 2; ++k) query_uv[2 * i + k] = uv[2 * Index(i, t) + k];
        break;
      }
    }
  }
}

TrackSet TrackSet::Window(int t0, int t1) const {
  TrackSet out(num_tracks, t1 - t0);
  bool requery = false;
  for (int i = 0; i < num_tracks; ++i) {
    for (int t = t0; t < t1; ++t) {
      const size_t src = Index(i, t), dst = out.Index(i, t - t0);
      for (int k = 0; k < 3; ++k) out.xyz[3 * dst + k] = xyz[3 * src + k];
      for (int k = 0; k < 2; ++k) out.uv[2 * dst + k] = uv[2 * src + k];
      out.occluded[dst] = occluded[src];
      out.valid[dst] = valid[src];
    }
    out.query_frame[i] = query_frame[i] - t0;
    for (int k = 0; k < 3; ++k) out.query_xyz[3 * i + k] = query_xyz[3 * i + k];
    for (int k = 0; k < 2; ++k) out.query_uv[2 * i + k] = query_uv[2 * i + k];
    if (query_frame[i] < t0 || query_frame[i] >= t1) requery = true;
  }
  if (requery) out.SetQueriesToFirstVisible();
  return out;
}

TrackSet TrackSet::Subset(const std::vector<int>& track_ids) const {
  TrackSet out(static_cast<int>(track_ids.size()), num_frames);
  for (size_t j = 0; j < track_ids.size(); ++j) {
    const int i = track_ids[j];
    for (int t = 0; t < num_frames; ++t) {
      const size_t src = Index(i, t), dst = out.Index(static_cast<int>(j), t);
      for (int k = 0; k < 3; ++k) out.xyz[3 * dst + k] = xyz[3 * src + k];
      for (int k = 0; k < 2; ++k) out.uv[2 * dst + k] = uv[2 * src + k];
      out.occluded[dst] = occluded[src];
      out.valid[dst] = valid[src];
    }
    out.query_frame[j] = query_frame[i];
    for (int k = 0; k < 3; ++k) out.query_xyz[3 * j + k] = query_xyz[3 * i + k];
    for (int k = 0; k < 2; ++k) out.query_uv[2 * j + k] = query_uv[2 * i + k];
  }
  return out;
}

std::string TrackSet::Validate() const {
  if (num_tracks < 0 || num_frames < 0) return "negative track or frame count";
  const size_t nt = static_cast<size_t>(num_tracks) * num_frames;
  if (xyz.size() != nt * 3) return fmt::format("xyz has {} values, expected N*T*3 = {}", xyz.size(), nt * 3);
  if (uv.size() != nt * 2) return fmt::format("uv has {} values, expected N*T*2 = {}", uv.size(), nt * 2);
  if (occluded.size() != nt) return fmt::format("occluded has {} values, expected N*T = {}", occluded.size(), nt);
  if (valid.size() != nt) return fmt::format("valid has {} values, expected N*T = {}", valid.size(), nt);
  if (query_frame.size() != static_cast<size_t>(num_tracks)) return "query_frame must have N entries";
  for (int i = 0; i < num_tracks; ++i) {
    if (query_frame[i] < -1 || query_frame[i] >= num_frames) {
      return fmt::format("track {} has query frame {} outside [0, {})", i, query_frame[i], num_frames);
    }
  }
  return "";
}

}  // namespace lt3d
