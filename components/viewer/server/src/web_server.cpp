#include "endoscan/viewer/web_server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace endoscan::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr auto kHttpTimeout = std::chrono::seconds(30);
constexpr const char* kAck = "ack:";

struct Pending {
  std::shared_ptr<const std::string> payload;
  bool binary = false;
};

bool read_file(const std::filesystem::path& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream text;
  text << in.rdbuf();
  *out = text.str();
  return true;
}

}  // namespace

std::string content_type(const std::string& path) {
  static const std::map<std::string, std::string> kTypes = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".png", "image/png"}, {".jpg", "image/jpeg"},
      {".svg", "image/svg+xml"}, {".ico", "image/x-icon"}};
  const auto it = kTypes.find(std::filesystem::path(path).extension().string());
  return it == kTypes.end() ? "application/octet-stream" : it->second;
}

class WsSession;

/// What every session shares with the server: the options, the sessions, the counters.
struct WebServer::Impl {
  WebServerOptions options;
  MessageHandler on_message;
  net::io_context io{1};
  tcp::acceptor acceptor{io};
  std::thread thread;
  std::atomic<int> port{0};
  mutable std::mutex mutex;
  std::set<std::shared_ptr<WsSession>> sessions;
  WebServerStats stats;

  void accept();
  void add(const std::shared_ptr<WsSession>& s);
  void remove(const std::shared_ptr<WsSession>& s, bool failed);
  void count(std::uint64_t WebServerStats::*field, std::uint64_t n = 1) {
    std::lock_guard<std::mutex> lock(mutex);
    stats.*field += n;
  }
  /// The file for a URL path, or false (404): the mapped files, else under root_dir.
  bool file_for(const std::string& target, std::string* body, std::string* type) const;
};

/// One browser's WebSocket: reads what it sends, writes the newest message of each channel.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, WebServer::Impl* server)
      : ws_(std::move(socket)), server_(server) {}

  void run(const http::request<http::string_body>& request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(server_->options.max_message_bytes);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  void post(const std::string& channel, const Pending& message) {
    net::post(ws_.get_executor(), [self = shared_from_this(), channel, message] {
      if (self->pending_.count(channel) != 0) self->server_->count(&WebServerStats::messages_replaced);
      self->pending_[channel] = message;
      if (!self->writing_) self->write_next();
    });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return server_->remove(shared_from_this(), true);
    server_->add(shared_from_this());
    read();
  }

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      const bool closed = ec == websocket::error::closed || ec == net::error::eof;
      return server_->remove(shared_from_this(), !closed);
    }
    server_->count(&WebServerStats::messages_received);
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    if (ws_.got_text() && text.rfind(kAck, 0) == 0) {
      awaiting_ack_.erase(text.substr(std::strlen(kAck)));
      if (!writing_) write_next();
    } else if (ws_.got_text() && server_->on_message) {
      server_->on_message(text);
    }
    read();
  }

  bool acknowledged(const std::string& channel) const {
    const auto& list = server_->options.acknowledged_channels;
    return std::find(list.begin(), list.end(), channel) != list.end();
  }

  // The channels take turns (the map's order), so a busy one cannot starve the others.
  // The first channel after the last one written, in the map's order, that may go now.
  std::map<std::string, Pending>::iterator next_writable() {
    auto it = pending_.upper_bound(last_channel_);
    for (std::size_t tried = 0; tried < pending_.size(); ++tried, ++it) {
      if (it == pending_.end()) it = pending_.begin();
      if (awaiting_ack_.count(it->first) == 0) return it;
    }
    return pending_.end();
  }

  void write_next() {
    const auto it = next_writable();
    if (it == pending_.end()) return;
    last_channel_ = it->first;
    if (acknowledged(it->first)) awaiting_ack_.insert(it->first);
    writing_message_ = it->second;
    pending_.erase(it);
    writing_ = true;
    ws_.binary(writing_message_.binary);
    ws_.async_write(net::buffer(*writing_message_.payload),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_write(ec); });
  }

  void on_write(beast::error_code ec) {
    writing_ = false;
    writing_message_ = Pending{};
    if (ec) return server_->remove(shared_from_this(), true);
    server_->count(&WebServerStats::messages_sent);
    write_next();
  }

  websocket::stream<beast::tcp_stream> ws_;
  WebServer::Impl* server_;  ///< outlives every session: its io_context holds them
  beast::flat_buffer buffer_;
  std::map<std::string, Pending> pending_;
  std::string last_channel_;
  std::set<std::string> awaiting_ack_;  ///< acknowledged channels with a message in flight
  Pending writing_message_;
  bool writing_ = false;
};

/// One browser's HTTP connection: files, or the upgrade to the WebSocket at /ws.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, WebServer::Impl* server)
      : stream_(std::move(socket)), server_(server) {}

  void run() { read(); }

 private:
  void read() {
    request_ = {};
    stream_.expires_after(kHttpTimeout);
    http::async_read(stream_, buffer_, request_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) return close();
    server_->count(&WebServerStats::http_requests);
    if (websocket::is_upgrade(request_) && request_.target() == "/ws") {
      stream_.expires_never();
      std::make_shared<WsSession>(stream_.release_socket(), server_)->run(request_);
      return;
    }
    respond();
  }

  void respond() {
    auto response = std::make_shared<http::response<http::string_body>>();
    response->version(request_.version());
    response->keep_alive(request_.keep_alive());
    response->set(http::field::server, "endoscan viewer");
    std::string body;
    std::string type;
    const std::string target(request_.target());
    if (request_.method() != http::verb::get) {
      response->result(http::status::method_not_allowed);
    } else if (server_->file_for(target, &body, &type)) {
      response->result(http::status::ok);
      response->set(http::field::content_type, type);
      response->set(http::field::cache_control, "no-cache");
      response->body() = std::move(body);
    } else {
      response->result(http::status::not_found);
      response->set(http::field::content_type, "text/plain");
      response->body() = "not found: " + target + "\n";
    }
    response->prepare_payload();
    http::async_write(stream_, *response, [self = shared_from_this(), response](beast::error_code ec, std::size_t) {
      if (ec || !response->keep_alive()) return self->close();
      self->read();
    });
  }

  void close() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
  }

  beast::tcp_stream stream_;
  WebServer::Impl* server_;  ///< outlives every session: its io_context holds them
  beast::flat_buffer buffer_;
  http::request<http::string_body> request_;
};

bool WebServer::Impl::file_for(const std::string& target, std::string* body, std::string* type) const {
  std::string path = target.substr(0, target.find('?'));
  if (path == "/") path = "/index.html";
  if (path.find("..") != std::string::npos || path.empty() || path.front() != '/') return false;
  std::filesystem::path file = std::filesystem::path(options.root_dir) / path.substr(1);
  for (const auto& [prefix, dir] : options.mapped_dirs) {
    if (path.rfind(prefix, 0) == 0) file = std::filesystem::path(dir) / path.substr(prefix.size());
  }
  *type = content_type(file.string());
  return std::filesystem::is_regular_file(file) && read_file(file, body);
}

void WebServer::Impl::accept() {
  acceptor.async_accept(net::make_strand(io), [this](beast::error_code ec, tcp::socket socket) {
    if (ec) return;  // the acceptor was closed: stopping
    std::make_shared<HttpSession>(std::move(socket), this)->run();
    accept();
  });
}

void WebServer::Impl::add(const std::shared_ptr<WsSession>& s) {
  std::lock_guard<std::mutex> lock(mutex);
  sessions.insert(s);
  ++stats.browsers_connected;
}

void WebServer::Impl::remove(const std::shared_ptr<WsSession>& s, bool failed) {
  std::lock_guard<std::mutex> lock(mutex);
  sessions.erase(s);
  if (failed) ++stats.sessions_failed;
}

WebServer::WebServer() = default;

WebServer::~WebServer() { stop(); }

core::Status WebServer::start(const WebServerOptions& options, MessageHandler on_message) {
  if (impl_) return core::Status::error("viewer: the server is already running");
  if (!std::filesystem::is_regular_file(std::filesystem::path(options.root_dir) / "index.html")) {
    return core::Status::error("viewer: no index.html in '" + options.root_dir + "'");
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->on_message = std::move(on_message);
  beast::error_code ec;
  const auto address = net::ip::make_address(options.address, ec);
  const std::string where = options.address + ":" + std::to_string(options.port);
  if (ec) return core::Status::error("viewer: '" + options.address + "' is not an IP address (e.g. 127.0.0.1 or 0.0.0.0)");
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(options.port));
  impl->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor.bind(endpoint, ec);
  if (!ec) impl->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) return core::Status::error("viewer: cannot listen on " + where + ": " + ec.message() + " (choose another port)");
  impl->port = impl->acceptor.local_endpoint().port();
  impl->accept();
  impl->thread = std::thread([raw = impl.get()] { raw->io.run(); });
  impl_ = std::move(impl);
  return core::Status::ok();
}

// No goodbye to the browsers: their sockets close, the I/O thread stops, and destroying the
// io_context destroys the sessions still waiting in it.
void WebServer::stop() {
  if (!impl_) return;
  net::post(impl_->io, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
    impl->io.stop();
  });
  impl_->thread.join();
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->sessions.clear();
  }
  impl_.reset();
}

int WebServer::port() const { return impl_ ? impl_->port.load() : 0; }

std::size_t WebServer::browsers() const {
  if (!impl_) return 0;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->sessions.size();
}

WebServerStats WebServer::stats() const {
  if (!impl_) return {};
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stats;
}

void WebServer::broadcast(const std::string& channel, const std::shared_ptr<const std::string>& payload, bool binary) {
  if (!impl_ || !payload) return;
  std::set<std::shared_ptr<WsSession>> sessions;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    sessions = impl_->sessions;
  }
  for (const auto& s : sessions) s->post(channel, Pending{payload, binary});
}

}  // namespace endoscan::viewer
