#pragma once
/// @file web_server.hpp
/// The viewer's HTTP and WebSocket server (Boost.Beast): static files for the page, one
/// WebSocket per browser for the live views, and what the browsers send back.

#include "endoscan/core/status.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::viewer {

/// Options of WebServer, with documented defaults.
struct WebServerOptions {
  /// Address to bind, default 127.0.0.1 (this machine only); 0.0.0.0 serves the LAN.
  std::string address = "127.0.0.1";
  /// TCP port, default 8080; 0 takes any free port (tests), which port() then tells.
  int port = 8080;
  /// Folder the page's files are served from ("/" is its index.html). Paths with ".." or
  /// outside it are refused (404).
  std::string root_dir;
  /// Extra folders outside root_dir, by URL prefix (e.g. "/three/" -> the npm package), so
  /// that the page can load libraries installed elsewhere; ".." is refused there too.
  std::vector<std::pair<std::string, std::string>> mapped_dirs;
  /// A browser message larger than this (bytes) closes that browser's socket, default 65536.
  std::size_t max_message_bytes = 65536;
  /// Channels with one message in flight per browser: the next waits until the browser sends
  /// the text "ack:<channel>" (consumed here, not passed on). Without it the socket's buffers
  /// queue seconds of frames for a slow browser; default none.
  std::vector<std::string> acknowledged_channels;
};

/// Counts since start, for the component's summary line.
struct WebServerStats {
  std::uint64_t http_requests = 0;
  std::uint64_t browsers_connected = 0;   ///< WebSocket sessions opened
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_replaced = 0;    ///< dropped unsent because a newer one of the channel came
  std::uint64_t messages_received = 0;
  std::uint64_t sessions_failed = 0;      ///< closed on an error (garbage, a message too large, a reset)
};

/// Serves the viewer's page and pushes live data to every connected browser over WebSocket
/// ("/ws"). A message is sent on a named channel; each browser keeps at most one unsent
/// message per channel, the newest, so a browser that cannot keep up gets fewer frames and
/// never slows the caller: broadcast() only hands the message over and returns; on an
/// acknowledged channel a browser also has at most one message of it in flight. Text the
/// browsers send comes to the handler on the server's thread. One thread runs all I/O; the
/// public methods may be called from any thread. A browser that disconnects or sends garbage
/// loses its own session only.
class WebServer {
 public:
  using MessageHandler = std::function<void(const std::string& text)>;

  WebServer();
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  /// Binds and starts serving; an error naming the address and port if it cannot (in use,
  /// no such address), or if root_dir has no index.html.
  core::Status start(const WebServerOptions& options, MessageHandler on_message);
  /// Closes every session and the listener; joins the I/O thread. Safe to call twice.
  void stop();
  /// The bound port (the chosen one when options.port was 0), 0 before start().
  int port() const;
  /// Browsers connected now.
  std::size_t browsers() const;
  WebServerStats stats() const;

  /// Sends `payload` to every connected browser on `channel` (binary or text frame),
  /// replacing an unsent message of that channel.
  void broadcast(const std::string& channel, const std::shared_ptr<const std::string>& payload, bool binary);

  /// The server's state, defined in the source (its sessions see it too).
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The Content-Type for a file name's extension ("application/octet-stream" if unknown).
std::string content_type(const std::string& path);

}  // namespace endoscan::viewer
