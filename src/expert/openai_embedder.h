// The "openai" embedder (module expert): a scene's text embedded by an
// OpenAI-compatible /embeddings model (e.g. text-embedding-v2), as unit vectors.
#pragma once

#include <memory>
#include <string>

#include "scene/embedder.h"

namespace sarad::llm {
class Client;
}

namespace sarad::expert {

// `client` must outlive the embedder; `batch` texts per request (DashScope
// v2: 25, v3/v4: 10).
std::unique_ptr<scene::Embedder> make_openai_embedder(llm::Client& client, std::string model, int dimensions, int batch);

}  // namespace sarad::expert
