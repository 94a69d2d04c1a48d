// The one translation unit that includes cpp-httplib.
#include <httplib.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "base/error.h"
#include "llm/transport.h"
#include "llm/url.h"

namespace sarad::llm {
namespace {

constexpr const char* kSystemCertificates = "/etc/ssl/certs/ca-certificates.crt";

void set_timeout(double seconds, const std::function<void(time_t, time_t)>& set) {
  const auto whole = static_cast<time_t>(seconds);
  set(whole, static_cast<time_t>((seconds - static_cast<double>(whole)) * 1e6));
}

class HttpTransport : public Transport {
 public:
  explicit HttpTransport(const Settings& s) : client_(parse_base_url(s.base_url).origin), read_timeout_s_(s.read_timeout_s) {
    client_.set_keep_alive(true);
    client_.set_tcp_nodelay(true);  // headers and body go out as separate writes
    set_timeout(s.connect_timeout_s, [&](time_t sec, time_t usec) { client_.set_connection_timeout(sec, usec); });
    set_timeout(s.read_timeout_s, [&](time_t sec, time_t usec) { client_.set_read_timeout(sec, usec); });
    set_timeout(s.read_timeout_s, [&](time_t sec, time_t usec) { client_.set_write_timeout(sec, usec); });
    if (std::filesystem::exists(kSystemCertificates)) client_.set_ca_cert_path(kSystemCertificates);
    client_.enable_server_certificate_verification(true);
    if (!s.api_key_env.empty()) {
      const char* key = std::getenv(s.api_key_env.c_str());
      if (key != nullptr && *key != '\0') headers_.emplace("Authorization", std::string("Bearer ") + key);
    }
  }

  HttpResponse post(const std::string& path, const std::string& body) override {
    HttpResponse out;
    const auto start = std::chrono::steady_clock::now();
    const httplib::Result result = client_.Post(path, headers_, body, "application/json");
    if (!result) {
      const httplib::Error e = result.error();
      const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      // httplib reports a read timeout and a connection closed mid-answer
      // alike; the time waited tells them apart
      const bool timed_out = e == httplib::Error::ConnectionTimeout ||
                             ((e == httplib::Error::Read || e == httplib::Error::Write) &&
                              waited >= 0.9 * read_timeout_s_);
      out.error = timed_out ? HttpResponse::Error::kTimeout : HttpResponse::Error::kConnection;
      out.error_text = timed_out ? "timed out after " + std::to_string(waited) + " s"
                                 : "connection failed (" + httplib::to_string(e) + ")";
      return out;
    }
    out.status = result->status;
    out.body = result->body;
    out.retry_after = result->get_header_value("Retry-After");
    return out;
  }

 private:
  httplib::Client client_;
  httplib::Headers headers_;
  double read_timeout_s_;
};

}  // namespace

std::unique_ptr<Transport> make_http_transport(const Settings& settings) {
  return std::make_unique<HttpTransport>(settings);
}

}  // namespace sarad::llm
