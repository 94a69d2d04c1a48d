#include "support/openai_stub.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <stdexcept>
#include <regex>

namespace sarad::testing {

using nlohmann::json;

std::string chat_reply(const std::string& text, const std::string& finish_reason) {
  return json{{"id", "chatcmpl-stub"},
              {"object", "chat.completion"},
              {"model", "stub-model"},
              {"choices", {{{"index", 0}, {"message", {{"role", "assistant"}, {"content", text}}}, {"finish_reason", finish_reason}}}},
              {"usage", {{"prompt_tokens", 100}, {"completion_tokens", 10}, {"total_tokens", 110}}}}
      .dump();
}

std::string chat_reply_with_logprobs(const std::string& token, const std::vector<std::pair<std::string, double>>& top) {
  json alternatives = json::array();
  for (const auto& [t, lp] : top) alternatives.push_back({{"token", t}, {"logprob", lp}});
  const double lp = top.empty() ? 0.0 : top.front().second;
  return json{{"model", "stub-model"},
              {"choices",
               {{{"index", 0},
                 {"message", {{"role", "assistant"}, {"content", token}}},
                 {"finish_reason", "length"},
                 {"logprobs", {{"content", {{{"token", token}, {"logprob", lp}, {"top_logprobs", alternatives}}}}}}}}},
              {"usage", {{"prompt_tokens", 50}, {"completion_tokens", 1}}}}
      .dump();
}

std::string error_reply(const std::string& code, const std::string& message) {
  return json{{"error", {{"code", code}, {"message", message}, {"type", code}}}}.dump();
}

// A minimal HTTP/1.1 server over POSIX sockets: a thread per connection,
// keep-alive, POST bodies by Content-Length. (Debian's cpp-httplib server
// listens with a backlog of 5, which drops connections a pool opens at once.)
struct StubServer::Impl {
  int listen_fd = -1;
  int port = 0;
  std::thread acceptor;
  std::atomic<bool> stopping{false};
  std::mutex connections_mutex;
  std::vector<std::thread> connections;
  std::vector<int> connection_fds;
  mutable std::mutex mutex;
  std::deque<StubReply> script;
  Responder responder = &StubServer::idle_driver;
  std::vector<std::string> bodies, authorizations;
};

namespace {

bool send_all(int fd, const std::string& data) {
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<size_t>(n);
  }
  return true;
}

const char* reason_phrase(int status) {
  switch (status) {
    case 200: return "OK";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 404: return "Not Found";
    case 429: return "Too Many Requests";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return "Status";
  }
}

// The value of header `name` (case-insensitive) in `head`.
std::string header_value(const std::string& head, const std::string& name) {
  std::string lower = head;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::string key = "\r\n" + name + ":";
  for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const size_t at = lower.find(key);
  if (at == std::string::npos) return "";
  size_t begin = at + key.size();
  while (begin < head.size() && head[begin] == ' ') ++begin;
  return head.substr(begin, head.find("\r\n", begin) - begin);
}

}  // namespace

StubReply StubServer::idle_driver(const std::string&, const json& request) {
  std::string prompt;
  if (request.contains("messages")) prompt = request["messages"].back().value("content", "");
  std::vector<int> ids;
  static const std::regex id(R"(Action_id: ([0-4]))");
  for (auto it = std::sregex_iterator(prompt.begin(), prompt.end(), id); it != std::sregex_iterator(); ++it)
    ids.push_back(std::stoi((*it)[1].str()));
  int action = ids.empty() ? 1 : ids.front();
  for (int a : ids) {
    if (a == 1) action = 1;
  }
  return {200, chat_reply("Keeping the lane is safe here.\nResponse to user:#### " + std::to_string(action)), "", 0, false};
}

StubServer::StubServer() : impl_(std::make_unique<Impl>()) {
  impl_->listen_fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  ::setsockopt(impl_->listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  if (::bind(impl_->listen_fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(impl_->listen_fd, 256) != 0)
    throw std::runtime_error("stub server: cannot listen on 127.0.0.1");
  socklen_t length = sizeof address;
  ::getsockname(impl_->listen_fd, reinterpret_cast<sockaddr*>(&address), &length);
  impl_->port = ntohs(address.sin_port);
  impl_->acceptor = std::thread([this] {
    for (;;) {
      const int fd = ::accept(impl_->listen_fd, nullptr, nullptr);
      if (fd < 0) return;  // the listening socket was shut down
      const int nodelay = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &nodelay, sizeof nodelay);
      std::lock_guard<std::mutex> lock(impl_->connections_mutex);
      impl_->connection_fds.push_back(fd);
      impl_->connections.emplace_back([this, fd] { serve(fd); });
    }
  });
}

void StubServer::serve(int fd) {
  std::string buffer;
  char chunk[65536];
  for (;;) {
    size_t head_end;
    while ((head_end = buffer.find("\r\n\r\n")) == std::string::npos) {
      const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      if (n <= 0) return;
      buffer.append(chunk, static_cast<size_t>(n));
    }
    const std::string head = buffer.substr(0, head_end + 2);
    const std::string content_length = header_value(head, "Content-Length");
    const size_t body_size = content_length.empty() ? 0 : std::stoul(content_length);
    while (buffer.size() < head_end + 4 + body_size) {
      const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      if (n <= 0) return;
      buffer.append(chunk, static_cast<size_t>(n));
    }
    const std::string body = buffer.substr(head_end + 4, body_size);
    buffer.erase(0, head_end + 4 + body_size);
    const size_t path_begin = head.find(' ') + 1;
    const std::string path = head.substr(path_begin, head.find(' ', path_begin) - path_begin);

    const int now = ++in_flight_;
    for (int seen = max_concurrent_.load(); now > seen && !max_concurrent_.compare_exchange_weak(seen, now);) {
    }
    ++requests_;
    StubReply reply;
    {
      std::unique_lock<std::mutex> lock(impl_->mutex);
      impl_->bodies.push_back(body);
      impl_->authorizations.push_back(header_value(head, "Authorization"));
      if (!impl_->script.empty()) {
        reply = impl_->script.front();
        impl_->script.pop_front();
      } else {
        const Responder responder = impl_->responder;
        lock.unlock();
        json request;
        try {
          request = json::parse(body);
        } catch (const json::exception&) {
        }
        reply = responder(path, request);
      }
    }
    if (reply.delay_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(reply.delay_s));
    --in_flight_;
    std::string response = "HTTP/1.1 " + std::to_string(reply.status) + " " + reason_phrase(reply.status) +
                           "\r\nContent-Type: application/json\r\nContent-Length: " +
                           std::to_string(reply.drop ? reply.body.size() + 100 : reply.body.size()) + "\r\n";
    if (!reply.retry_after.empty()) response += "Retry-After: " + reply.retry_after + "\r\n";
    response += "\r\n";
    if (reply.drop) {  // the headers, then the connection goes away
      send_all(fd, response);
      ::shutdown(fd, SHUT_RDWR);
      return;
    }
    if (!send_all(fd, response + reply.body)) return;
  }
}

StubServer::~StubServer() {
  ::shutdown(impl_->listen_fd, SHUT_RDWR);
  ::close(impl_->listen_fd);
  impl_->acceptor.join();
  std::lock_guard<std::mutex> lock(impl_->connections_mutex);
  for (int fd : impl_->connection_fds) ::shutdown(fd, SHUT_RDWR);
  for (auto& t : impl_->connections) t.join();
  for (int fd : impl_->connection_fds) ::close(fd);
}

std::string StubServer::base_url() const { return "http://127.0.0.1:" + std::to_string(impl_->port) + "/v1"; }

void StubServer::script(std::vector<StubReply> replies) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (auto& r : replies) impl_->script.push_back(std::move(r));
}

void StubServer::set_responder(Responder responder) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->responder = std::move(responder);
}

std::vector<std::string> StubServer::bodies() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->bodies;
}

std::vector<std::string> StubServer::authorizations() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->authorizations;
}

}  // namespace sarad::testing
