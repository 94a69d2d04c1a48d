#include "expert/openai_embedder.h"

#include "llm/client.h"

namespace sarad::expert {
namespace {

using scene::EmbedInput;
using scene::Embedder;

class OpenAiEmbedder : public Embedder {
 public:
  OpenAiEmbedder(llm::Client& client, std::string model, int dimensions, int batch)
      : client_(client), model_(std::move(model)), dimensions_(dimensions), batch_(batch) {}
  std::string name() const override { return "openai:" + model_; }
  int dimension() const override { return dimensions_; }
  std::vector<std::vector<float>> embed(const std::vector<EmbedInput>& inputs) override {
    std::vector<std::string> texts;
    for (const EmbedInput& in : inputs) texts.push_back(in.scene_text);
    std::vector<std::vector<float>> out = client_.embed(texts, dimensions_, batch_, model_);
    for (auto& v : out) scene::normalise(&v);
    return out;
  }

 private:
  llm::Client& client_;
  std::string model_;
  int dimensions_, batch_;
};

}  // namespace

std::unique_ptr<scene::Embedder> make_openai_embedder(llm::Client& client, std::string model, int dimensions, int batch) {
  return std::make_unique<OpenAiEmbedder>(client, std::move(model), dimensions, batch);
}

}  // namespace sarad::expert
