// Recorded trajectories as recordings: the JSON-lines format of
// tests/data/highway-env/README.md, written by highway-env's recorder or by
// `sarad sim --actions ... [--frames]`. With "frames" every simulation
// sub-step is a frame; without, one frame per policy step.
#pragma once

#include <string>

#include "render/recording.h"

namespace sarad::render {

// Throws InputError naming the file and line on anything malformed.
Recording read_trajectory(const std::string& path);

}  // namespace sarad::render
