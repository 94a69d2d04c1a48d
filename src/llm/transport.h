// The seam between the client and the network: one HTTP POST.
#pragma once

#include <memory>
#include <string>

#include "llm/settings.h"

namespace sarad::llm {

struct HttpResponse {
  enum class Error { kNone, kConnection, kTimeout };
  Error error = Error::kNone;
  std::string error_text;    // for kConnection / kTimeout
  int status = 0;
  std::string body;
  std::string retry_after;   // the Retry-After header, "" when absent
};

// A persistent connection to one server. Not thread-safe: the client gives
// each worker its own.
class Transport {
 public:
  virtual ~Transport() = default;
  // POSTs JSON `body` to `path` (e.g. "/v1/chat/completions").
  virtual HttpResponse post(const std::string& path, const std::string& body) = 0;
};

// A connection over HTTP or HTTPS (certificates verified against the
// system's store) to the scheme, host and port of `settings.base_url`.
std::unique_ptr<Transport> make_http_transport(const Settings& settings);

}  // namespace sarad::llm
