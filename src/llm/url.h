// base_url = scheme "://" host [":" port] [path], e.g.
// "https://dashscope-intl.aliyuncs.com/compatible-mode/v1".
#pragma once

#include <string>

namespace sarad::llm {

struct BaseUrl {
  std::string origin;  // "https://host:port" (the port only when given)
  std::string path;    // "/compatible-mode/v1", no trailing slash ("" for none)
  // "https://host/path": the server as the response cache knows it. The port
  // is left out: a local server restarted on another port gives the same answers.
  std::string cache_identity;
};

// Throws InputError naming the URL when it is not http(s)://host[...].
BaseUrl parse_base_url(const std::string& url);

}  // namespace sarad::llm
