// The viewer's web server on a free loopback port, driven by Beast's own synchronous client:
// the page's files (and nothing outside its folder), the WebSocket both ways, the newest
// message only for a browser that does not read, garbage and a browser that disconnects.
#include "endoscan/viewer/web_server.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using endoscan::viewer::WebServer;
using endoscan::viewer::WebServerOptions;

bool eventually(const std::function<bool()>& condition, double timeout_s = 5.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

class WebServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() / ("endoscan_viewer_" + std::to_string(getpid()));
    std::filesystem::create_directories(root_ / "js");
    std::ofstream(root_ / "index.html") << "<html>endoscan</html>";
    std::ofstream(root_ / "js" / "main.js") << "console.log(1);";
    std::ofstream(root_.string() + "_secret.txt") << "secret";
    std::filesystem::create_directories(root_.string() + "_lib/build");
    std::ofstream(root_.string() + "_lib/build/three.module.js") << "export const three = 3;";
    WebServerOptions options;
    options.port = 0;
    options.root_dir = root_.string();
    options.mapped_dirs = {{"/three/", root_.string() + "_lib/"}};
    options.max_message_bytes = 1024;
    options.acknowledged_channels = {"camera"};
    ASSERT_TRUE(server_.start(options, [this](const std::string& text) {
      std::lock_guard<std::mutex> lock(mutex_);
      received_.push_back(text);
    }));
    ASSERT_GT(server_.port(), 0);
  }
  void TearDown() override {
    server_.stop();
    std::filesystem::remove_all(root_);
    std::filesystem::remove(root_.string() + "_secret.txt");
    std::filesystem::remove_all(root_.string() + "_lib");
  }

  http::response<http::string_body> get(const std::string& target) {
    net::io_context io;
    beast::tcp_stream stream(io);
    stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(server_.port())));
    http::request<http::empty_body> request(http::verb::get, target, 11);
    request.set(http::field::host, "127.0.0.1");
    http::write(stream, request);
    beast::flat_buffer buffer;
    http::response<http::string_body> response;
    http::read(stream, buffer, response);
    return response;
  }

  struct Browser {
    net::io_context io;
    websocket::stream<tcp::socket> ws{io};
    explicit Browser(int port) {
      ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
      ws.handshake("127.0.0.1", "/ws");
    }
    std::string read() {
      beast::flat_buffer buffer;
      ws.read(buffer);
      return beast::buffers_to_string(buffer.data());
    }
  };

  std::vector<std::string> received() {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }

  std::filesystem::path root_;
  WebServer server_;
  std::mutex mutex_;
  std::vector<std::string> received_;
};

TEST_F(WebServerTest, ServesThePageAndNothingOutsideItsFolder) {
  const auto index = get("/");
  EXPECT_EQ(index.result(), http::status::ok);
  EXPECT_EQ(index.body(), "<html>endoscan</html>");
  EXPECT_EQ(index[http::field::content_type], "text/html; charset=utf-8");
  const auto js = get("/js/main.js?v=2");
  EXPECT_EQ(js.result(), http::status::ok);
  EXPECT_EQ(js[http::field::content_type], "text/javascript; charset=utf-8");
  EXPECT_EQ(get("/three/build/three.module.js").body(), "export const three = 3;");
  EXPECT_EQ(get("/three/../" + root_.filename().string() + "_secret.txt").result(), http::status::not_found);
  EXPECT_EQ(get("/missing.js").result(), http::status::not_found);
  const std::string escape = "/../" + root_.filename().string() + "_secret.txt";
  EXPECT_EQ(get(escape).result(), http::status::not_found);
}

TEST_F(WebServerTest, BroadcastsReachEveryBrowserAndTheirTextComesBack) {
  Browser a(server_.port());
  Browser b(server_.port());
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 2; }));
  server_.broadcast("status", std::make_shared<const std::string>("{\"state\":\"LOCAL\"}"), false);
  EXPECT_EQ(a.read(), "{\"state\":\"LOCAL\"}");
  EXPECT_EQ(b.read(), "{\"state\":\"LOCAL\"}");
  server_.broadcast("frame", std::make_shared<const std::string>(std::string("\x00\xff\x10", 3)), true);
  EXPECT_EQ(a.read(), std::string("\x00\xff\x10", 3));
  EXPECT_TRUE(a.ws.got_binary());
  a.ws.write(net::buffer(std::string("{\"pick\":[640,360]}")));
  ASSERT_TRUE(eventually([&] { return received().size() == 1; }));
  EXPECT_EQ(received().front(), "{\"pick\":[640,360]}");
}

// A browser that reads nothing: broadcast() returns at once however many frames are sent, and
// when the browser reads again it gets the newest frame of the channel, not the backlog.
TEST_F(WebServerTest, ABrowserThatDoesNotReadGetsTheNewestFrameOnly) {
  Browser slow(server_.port());
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 1; }));
  const auto big = std::make_shared<const std::string>(std::string(2'000'000, 'x'));
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) server_.broadcast("mosaic", big, true);
  server_.broadcast("mosaic", std::make_shared<const std::string>("newest"), true);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(200));
  ASSERT_TRUE(eventually([&] { return server_.stats().messages_replaced >= 40; }));
  std::string last;
  while (last != "newest") {
    last = slow.read();
    ASSERT_TRUE(last == "newest" || last.size() == big->size());
  }
  EXPECT_LE(server_.stats().messages_sent, 3U);  // the one in flight, maybe one queued, the newest
}

// On an acknowledged channel the browser has one frame in flight: the next (the newest) comes
// after its "ack:camera", so a slow browser's socket never holds a backlog of old frames.
TEST_F(WebServerTest, AnAcknowledgedChannelWaitsForTheBrowsersAck) {
  Browser b(server_.port());
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 1; }));
  server_.broadcast("camera", std::make_shared<const std::string>("frame 1"), true);
  EXPECT_EQ(b.read(), "frame 1");
  for (int i = 2; i <= 5; ++i) server_.broadcast("camera", std::make_shared<const std::string>("frame " + std::to_string(i)), true);
  server_.broadcast("status", std::make_shared<const std::string>("other channels go on"), false);
  EXPECT_EQ(b.read(), "other channels go on");
  ASSERT_TRUE(eventually([&] { return server_.stats().messages_replaced >= 3; }));
  ASSERT_TRUE(eventually([&] { return server_.stats().messages_sent == 2U; }));  // frame 1 and the status
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(server_.stats().messages_sent, 2U);  // the camera waits for its ack
  b.ws.text(true);
  b.ws.write(net::buffer(std::string("ack:camera")));
  EXPECT_EQ(b.read(), "frame 5");
  EXPECT_TRUE(received().empty());  // the ack is the server's, not the handler's
}

TEST_F(WebServerTest, GarbageOrADisconnectEndsThatBrowserOnly) {
  {
    Browser gone(server_.port());
    ASSERT_TRUE(eventually([&] { return server_.browsers() == 1; }));
  }  // closed without a goodbye
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 0; }));
  Browser garbage(server_.port());
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 1; }));
  garbage.ws.binary(true);
  garbage.ws.write(net::buffer(std::string(4096, '\x7f')));  // over max_message_bytes
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 0; }));
  EXPECT_GE(server_.stats().sessions_failed, 1U);
  // Not HTTP at all, on a raw socket.
  {
    net::io_context io;
    tcp::socket raw(io);
    raw.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(server_.port())));
    net::write(raw, net::buffer(std::string("\x16\x03\x01 not http\r\n\r\n")));
  }
  Browser fine(server_.port());
  ASSERT_TRUE(eventually([&] { return server_.browsers() == 1; }));  // registered once accepted
  server_.broadcast("status", std::make_shared<const std::string>("still here"), false);
  EXPECT_EQ(fine.read(), "still here");
  EXPECT_EQ(get("/").result(), http::status::ok);
}

TEST(WebServer, APortInUseOrAMissingPageIsAnErrorThatSaysWhat) {
  const auto root = std::filesystem::temp_directory_path() / ("endoscan_viewer_b_" + std::to_string(getpid()));
  std::filesystem::create_directories(root);
  WebServer first;
  WebServerOptions options;
  options.port = 0;
  options.root_dir = root.string();
  const auto missing = first.start(options, nullptr);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("index.html"), std::string::npos);
  std::ofstream(root / "index.html") << "x";
  ASSERT_TRUE(first.start(options, nullptr));
  WebServer second;
  options.port = first.port();
  const auto in_use = second.start(options, nullptr);
  ASSERT_FALSE(in_use);
  EXPECT_NE(in_use.message().find(std::to_string(first.port())), std::string::npos) << in_use.message();
  options.address = "not-an-address";
  EXPECT_FALSE(second.start(options, nullptr));
  first.stop();
  std::filesystem::remove_all(root);
}

}  // namespace
