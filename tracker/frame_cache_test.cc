// Tests of tracker::FrameCache: reusing the backbone's encodings of a video gives the bits of
// encoding every frame again, is shared only between trackers whose backbones agree, keeps to its
// byte budget and refuses a second video.
#include <filesystem>

// LibTorch first: c10 defines its own CHECK (an abort, not a Catch assertion), and Catch's must win.
#include <torch/torch.h>
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/parallel.h"
#include "synth/options.h"
#include "synth/synth.h"
#include "tracker/test_nets.h"
#include "tracker/tracker.h"

namespace lt3d::tracker {
namespace {

namespace fs = std::filesystem;

using test::Scratch;
using test::TinyOptions;

// A small kubric-like video whose queries sit on random visible frames, so Track runs both the
// forward and the time-reversed pass.
Sequence SmallVideo(uint64_t seed) {
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.seed = seed;
  options.num_frames = 6;
  options.width = 64;
  options.height = 48;
  options.num_tracks = 24;
  options.query_mode = QueryMode::kStrided;
  return synth::GenerateSequence(options);
}

bool SameTracks(const Prediction& a, const Prediction& b) {
  return a.tracks.xyz == b.tracks.xyz && a.tracks.uv == b.tracks.uv && a.tracks.occluded == b.tracks.occluded &&
         a.occlusion_score == b.occlusion_score;
}

TrackOptions Options(const fs::path& checkpoint, bool chain) {
  TrackOptions options;
  options.checkpoint = checkpoint;
  options.chain = chain;
  options.threads = 1;
  return options;
}

}  // namespace

TEST_CASE("frame_cache_reuse_gives_the_bits_of_encoding_again", "[tracker]") {
  SetNumThreads(1);
  // Stage 1 (dir a), stage 2 from it (dir b: its backbone frozen, so the same as a's), and a stage 1
  // of another seed (dir c: another backbone).
  const fs::path a = Scratch("cache_a"), b = Scratch("cache_b"), c = Scratch("cache_c");
  Train(TinyOptions(a, "sceneflow", 1));
  TrainOptions stage2 = TinyOptions(b, "track", 1);
  stage2.init = a / "sceneflow.pt";
  Train(stage2);
  TrainOptions other = TinyOptions(c, "sceneflow", 1);
  other.seed = 7;
  Train(other);

  const Sequence video = SmallVideo(11);
  const int frames = video.NumFrames();
  Tracker fused(Options(b / "track.pt", false));
  Tracker chain(Options(a / "sceneflow.pt", true));
  Tracker unrelated(Options(c / "sceneflow.pt", true));

  // Without a cache of the caller's: the time-reversed pass takes the frames the forward pass
  // encoded, so each frame is encoded once.
  TrackStats alone_stats;
  const Prediction fused_alone = fused.Track(video, &alone_stats);
  CHECK(alone_stats.frames_encoded == frames);
  CHECK(alone_stats.frames_reused > 0);
  const Prediction chain_alone = chain.Track(video);
  const Prediction unrelated_alone = unrelated.Track(video);
  // The three are different networks (else the checks below could not tell them apart).
  REQUIRE_FALSE(SameTracks(chain_alone, unrelated_alone));
  REQUIRE_FALSE(SameTracks(chain_alone, fused_alone));

  // Budget 0: nothing is kept, every load encodes, the same bits.
  FrameCache none(0);
  TrackStats none_stats;
  CHECK(SameTracks(fused.Track(video, &none_stats, &none), fused_alone));
  CHECK(none_stats.frames_reused == 0);
  CHECK(none_stats.frames_encoded == alone_stats.frames_encoded + alone_stats.frames_reused);
  CHECK(none.Frames() == 0);
  CHECK(none.Bytes() == 0);

  // One cache for the three: the chain tracker shares the fused tracker's backbone and encodes
  // nothing; the unrelated one encodes every frame anew.
  FrameCache shared;
  TrackStats s1, s2, s3;
  CHECK(SameTracks(fused.Track(video, &s1, &shared), fused_alone));
  CHECK(s1.frames_encoded == frames);
  CHECK(shared.Frames() == frames);
  CHECK(shared.Bytes() > 0);
  CHECK(SameTracks(chain.Track(video, &s2, &shared), chain_alone));
  CHECK(s2.frames_encoded == 0);
  CHECK(s2.frames_reused > 0);
  CHECK(SameTracks(unrelated.Track(video, &s3, &shared), unrelated_alone));
  CHECK(s3.frames_encoded == frames);
  CHECK(shared.Frames() == 2 * frames);
  // Reused encodings keep their own compression statistics (a use's decoding marks are its own).
  TrackStats again;
  fused.Track(video, &again, &shared);
  CHECK(again.compression_ratio == alone_stats.compression_ratio);

  // A budget for about half the frames: the rest are encoded on every use, the same bits.
  FrameCache half(shared.Bytes() / 4);
  TrackStats h;
  CHECK(SameTracks(fused.Track(video, &h, &half), fused_alone));
  CHECK(half.Frames() > 0);
  CHECK(half.Frames() < frames);
  CHECK(half.Bytes() <= shared.Bytes() / 4);
  CHECK(h.frames_encoded > frames);

  // A second video in the same cache is refused, naming both.
  const Sequence second = SmallVideo(12);
  CHECK_THROWS_AS(fused.Track(second, nullptr, &shared), InvalidArgument);
  CHECK_THROWS_WITH(fused.Track(second, nullptr, &shared),
                    Catch::Contains(second.name) && Catch::Contains(video.name) && Catch::Contains("one cache per video"));
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(c);
}

}  // namespace lt3d::tracker
