// The replay viewer: one self-contained HTML page (no network, no files
// beside it) that draws the episode on a canvas in the renderer's look, with
// play/pause, a step slider, speed control and, per step, the action, its
// source, the predicted collision risk, the reward and the scene text.
//
// The page opens at `#frame=N` when given, and plays at once with `#play`.
#pragma once

#include <string>

#include "sim/top_down.h"
#include "render/recording.h"

namespace sarad::render {

// `zoom` scales the view's pixels (the page draws vectors, so a zoomed view stays sharp).
std::string viewer_html(const Recording& recording, const sim::ViewOptions& view, int zoom = 2);

}  // namespace sarad::render
