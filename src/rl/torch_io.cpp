#include "rl/torch_io.h"

#include <sstream>

#include "base/binary_io.h"

namespace sarad::rl {
namespace {

template <typename Saveable>
void save_archive(const Saveable& object, std::ostream& out) {
  torch::serialize::OutputArchive archive;
  object.save(archive);
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_string(out, bytes.str());
}

template <typename Loadable>
void load_archive(Loadable& object, std::istream& in, const char* what) {
  std::istringstream bytes(read_string(in));
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(bytes);
    object.load(archive);
  } catch (const c10::Error& e) {
    throw CorruptData(std::string(what) + ": " + e.what_without_backtrace());
  }
}

}  // namespace

void save_module(const torch::nn::Module& module, std::ostream& out) { save_archive(module, out); }
void save_optimizer(const torch::optim::Optimizer& optimizer, std::ostream& out) { save_archive(optimizer, out); }
void load_module(torch::nn::Module& module, std::istream& in) { load_archive(module, in, "network weights"); }
void load_optimizer(torch::optim::Optimizer& optimizer, std::istream& in) { load_archive(optimizer, in, "optimizer state"); }

}  // namespace sarad::rl
