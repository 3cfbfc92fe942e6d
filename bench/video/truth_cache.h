// The ground truth of a video benchmark run, R_M's full render of every camera, kept on disk:
// rendering is the expensive part of a run, and every codec and setting of a scene and path is
// judged against the same frames. A folder holds one sequence: frame_NNNN.png and truth.txt
// (the key the frames were rendered for and the wall time the render took).
#pragma once

#include <string>

#include "base/status.h"
#include "video_codec.h"

namespace ibrac::video {

// Fills seq->frames and seq->render_seconds for seq->cameras. Takes the frames from `dir` when
// it holds them for exactly `key` (the scene, size, path and quality, as text) and frame 0
// renders to the same pixels today (a renderer that changed since makes the cache stale);
// otherwise renders them all and writes them there. An empty `dir` renders without caching.
Status load_or_render_truth(const std::string& dir, const std::string& key,
                            const std::string& label, Sequence* seq);

}  // namespace ibrac::video
