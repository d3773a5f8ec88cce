// teleop-ws-probe: a test client of teleop-monitor (Boost.Beast), for the system tests.
//   get     --port P [--path /frame.json]         prints the body (exit 1 unless HTTP 200)
//   wait    --port P --expect KEY=VALUE ... [--timeout S]
//           polls /frame.json every 50 ms until every KEY (dotted path, e.g. master.data,
//           slave.mode) has VALUE (an array as [1,2]); prints the frame; exit 1 on timeout
//   backfill --port P [--out JSON]
//           connects to /ws as a new client and reads its first message (the monitor's last
//           window, "backfill"); prints one JSON line: its type, its frames, how many of them
//           have data and the session time they span; writes the message to JSON
//   watch   --port P --clients N --stalled K --seconds S [--frames-out CSV]
//           N WebSocket clients that read (each sends some junk the monitor must ignore) and K
//           that stop reading after their first frame, for S s; prints one JSON line: each
//           reading client's frames and rate, the monitor's dropped count, whether the stalled
//           ones were still connected. Client 0's frames go to CSV
//           (n,t_s,slave_seq,q_s...,mode_m,mode_s)
//   page    --devtools PORT [--navigate URL] [--wait-js EXPR [--timeout S]] [--js EXPR]
//           [--screenshot PNG]
//           drives a headless Chromium started with --remote-debugging-port=PORT through the
//           DevTools protocol: opens URL (if given), waits until EXPR (JavaScript, on the page)
//           is true, prints the string value of --js, writes a screenshot of the page;
//           --click SELECTOR (repeatable) first clicks an element's centre with
//           Input.dispatchMouseEvent (then the wait: what the click should bring about)
//   drag    --devtools PORT --path "x1,y1;x2,y2;..." [--relative] [--seconds S] [--hold S]
//           [--step-ms 20] [--screenshot PNG]
//           drags the master's end effector on the page's arm view (teleop-monitor --drive) with
//           DevTools pointer input: mousePressed at teleopDrive.ee_client, mouseMoved (buttons 1)
//           every step through the path's points [m] (--relative: offsets from the end effector),
//           at constant speed over S s, each through teleopDrive.clientOf; held --hold s,
//           mouseReleased; the screenshot half-way along the path. Prints one JSON line: the points sent
//           [t_s, x_m, y_m, client x, client y] and teleopDrive.q_ref at the end; exit 1 if the
//           press did not start a drag
//   compare --frames CSV --recording SLAVE/recording.mcap [--tol 0.05] [--side slave|master]
//           each frame's q_s (or the master's q_m, with --side master and that side's recording)
//           against the recording's at the same step; prints a JSON line with the points compared
//           and the largest difference; exit 1 if any exceeds tol
#include <sys/socket.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/core/detail/base64.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "teleop/core/json.hpp"
#include "teleop/core/log.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using teleop::json::Json;

struct Target {
  std::string host = "127.0.0.1";
  std::string port = "8080";
};

// One HTTP GET; the status code and body (status 0: could not connect).
std::pair<int, std::string> get(const Target& t, const std::string& path) {
  try {
    net::io_context ioc;
    tcp::resolver resolver(ioc);
    beast::tcp_stream stream(ioc);
    stream.expires_after(std::chrono::seconds(5));
    stream.connect(resolver.resolve(t.host, t.port));
    http::request<http::empty_body> req(http::verb::get, path, 11);
    req.set(http::field::host, t.host + ":" + t.port);
    http::write(stream, req);
    beast::flat_buffer buf;
    http::response<http::string_body> res;
    http::read(stream, buf, res);
    beast::error_code ec;
    stream.socket().shutdown(tcp::socket::shutdown_both, ec);
    return {static_cast<int>(res.result_int()), res.body()};
  } catch (const std::exception&) {
    return {0, ""};
  }
}

// The value at a dotted path, as text: true/false, null, a number (%g) or a string.
std::string at(const Json& j, const std::string& path) {
  const Json* cur = &j;
  std::stringstream ss(path);
  std::string key;
  while (std::getline(ss, key, '.')) {
    if (cur->type != Json::Type::kObject || !cur->has(key)) return "<missing>";
    cur = &(*cur)[key];
  }
  switch (cur->type) {
    case Json::Type::kNull:
      return "null";
    case Json::Type::kBool:
      return cur->b ? "true" : "false";
    case Json::Type::kNumber: {
      char b[64];
      std::snprintf(b, sizeof b, "%g", cur->number);
      return b;
    }
    case Json::Type::kString:
      return cur->str;
    case Json::Type::kArray: {
      std::string out = "[";
      for (const Json& e : cur->array) {
        char b[64];
        std::snprintf(b, sizeof b, "%g", e.type == Json::Type::kNumber ? e.number : NAN);
        out += (out.size() > 1 ? "," : "") + std::string(b);
      }
      return out + "]";
    }
    default:
      return "<composite>";
  }
}

int cmd_backfill(const Target& t, const std::string& out) {
  std::string text;
  try {
    net::io_context ioc;
    tcp::resolver resolver(ioc);
    websocket::stream<tcp::socket> ws(ioc);
    ws.next_layer().connect(resolver.resolve(t.host, t.port).begin()->endpoint());
    ws.read_message_max(64 << 20);
    ws.handshake(t.host, "/ws");
    beast::flat_buffer buf;
    ws.read(buf);
    text = beast::buffers_to_string(buf.data());
    beast::error_code ec;
    ws.next_layer().close(ec);
  } catch (const std::exception& e) {
    teleop::log::error("teleop-ws-probe backfill", "%s", e.what());
    return 1;
  }
  if (!out.empty()) std::ofstream(out) << text;
  const Json j = teleop::json::parse_json(text);
  const std::string type = j.has("type") ? j["type"].str : "";
  long frames = 0, with_data = 0;
  double t_first = NAN, t_last = NAN;
  if (type == "backfill") {
    for (const Json& f : j["frames"].array) {
      ++frames;
      if (f["t_s"].type != Json::Type::kNumber || !(f["master"]["data"].b || f["slave"]["data"].b))
        continue;
      ++with_data;
      if (std::isnan(t_first)) t_first = f["t_s"].num();
      t_last = f["t_s"].num();
    }
  }
  std::printf(
      "{\"type\": \"%s\", \"frames\": %ld, \"with_data\": %ld, \"t_first_s\": %.3f, "
      "\"t_last_s\": %.3f, \"span_s\": %.3f}\n",
      type.c_str(), frames, with_data, t_first, t_last, t_last - t_first);
  return type == "backfill" ? 0 : 1;
}

int cmd_wait(const Target& t, const std::vector<std::string>& expect, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::string body, why = "no answer";
  while (std::chrono::steady_clock::now() < end) {
    const auto [code, b] = get(t, "/frame.json");
    body = b;
    if (code == 200 && b != "null") {
      try {
        const Json j = teleop::json::parse_json(b);
        bool all = true;
        for (const std::string& e : expect) {
          const std::size_t eq = e.find('=');
          const std::string got = at(j, e.substr(0, eq));
          if (got != e.substr(eq + 1)) {
            all = false;
            why = e.substr(0, eq) + " is " + got;
            break;
          }
        }
        if (all) {
          std::printf("%s\n", b.c_str());
          return 0;
        }
      } catch (const std::exception& ex) {
        why = ex.what();
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // polling period
  }
  teleop::log::error("teleop-ws-probe wait", "timed out after %.0f s (%s); last frame: %s",
                     timeout_s, why.c_str(), body.c_str());
  return 1;
}

struct ClientResult {
  long frames = 0;
  double first_s = 0, last_s = 0;  // since the start, of the first and last frame
  bool ok = true;
  std::string error;
  std::string last_frame;
};

int cmd_watch(const Target& t, int clients, int stalled, double seconds,
              const std::string& frames_out) {
  std::atomic<bool> stop{false};
  std::vector<ClientResult> results(static_cast<std::size_t>(clients + stalled));
  std::vector<std::thread> threads;
  const auto t0 = std::chrono::steady_clock::now();
  const auto since = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::ofstream csv;
  if (!frames_out.empty()) csv.open(frames_out);
  for (int c = 0; c < clients + stalled; ++c) {
    threads.emplace_back([&, c] {
      ClientResult& r = results[static_cast<std::size_t>(c)];
      const bool reads = c < clients;
      try {
        net::io_context ioc;
        tcp::resolver resolver(ioc);
        websocket::stream<tcp::socket> ws(ioc);
        if (!reads) {
          // A small receive buffer (before connecting: it sets the window), so that the stall
          // reaches the monitor's queue quickly.
          ws.next_layer().open(tcp::v4());
          ws.next_layer().set_option(net::socket_base::receive_buffer_size(4096));
        }
        // One endpoint, connected on this socket (a range connect would reopen it).
        ws.next_layer().connect(resolver.resolve(t.host, t.port).begin()->endpoint());
        ws.handshake(t.host, "/ws");
        ws.text(true);
        ws.write(net::buffer(std::string("{\"junk\": [1,2,3], \"subscribe\": \"everything\"}")));
        ws.write(net::buffer(std::string("not json at all \x01\x02")));
        beast::flat_buffer buf;
        while (!stop.load()) {
          ws.read(buf);
          const std::string text = beast::buffers_to_string(buf.data());
          buf.consume(buf.size());
          // The first message is the monitor's window so far (one "backfill"), not a frame.
          if (text.rfind("{\"type\": \"backfill\"", 0) == 0) {
            if (!reads) {
              while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
              break;
            }
            continue;
          }
          const double now = since();
          if (r.frames == 0) r.first_s = now;
          r.last_s = now;
          ++r.frames;
          r.last_frame = text;
          if (!reads) {
            // Stop reading: stay connected and silent until the end.
            while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
            break;
          }
          if (c == 0 && csv.is_open()) {
            try {
              const Json j = teleop::json::parse_json(text);
              const Json& s = j["slave"];
              if (s["data"].b && s["q"].type == Json::Type::kArray) {
                csv << j["n"].num() << "," << s["t_s"].num() << ","
                    << static_cast<long long>(s["seq"].num());
                for (double q : s["q"].numbers()) csv << "," << q;
                csv << "," << at(j, "master.mode") << "," << at(j, "slave.mode") << "\n";
              }
            } catch (const std::exception&) {
              r.ok = false;
              r.error = "frame not JSON";
            }
          }
        }
        beast::error_code ec;
        ws.next_layer().close(ec);
      } catch (const std::exception& e) {
        r.ok = false;
        r.error = e.what();
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));  // the watch window
  // The stalled clients' view from the monitor, before anyone leaves.
  const auto [code, frame] = get(t, "/frame.json");
  stop.store(true);
  // Reading clients return with their next frame; stalled ones poll `stop`.
  for (auto& th : threads) th.join();
  std::string dropped = "null", monitor_clients = "null";
  if (code == 200) {
    const Json j = teleop::json::parse_json(frame);
    dropped = at(j, "monitor.dropped");
    monitor_clients = at(j, "monitor.clients");
  }
  std::printf("{\"clients\": [");
  bool all_ok = true;
  for (int c = 0; c < clients + stalled; ++c) {
    const ClientResult& r = results[static_cast<std::size_t>(c)];
    const double span = r.last_s - r.first_s;
    const double rate = r.frames > 1 && span > 0 ? static_cast<double>(r.frames - 1) / span : 0.0;
    std::printf("%s{\"reads\": %s, \"frames\": %ld, \"rate_hz\": %.2f, \"ok\": %s%s%s%s}",
                c ? ", " : "", c < clients ? "true" : "false", r.frames, rate,
                r.ok ? "true" : "false", r.error.empty() ? "" : ", \"error\": \"", r.error.c_str(),
                r.error.empty() ? "" : "\"");
    all_ok = all_ok && r.ok;
  }
  std::printf("], \"monitor_clients\": %s, \"monitor_dropped\": %s}\n", monitor_clients.c_str(),
              dropped.c_str());
  return all_ok ? 0 : 1;
}

// A DevTools session on the first page of a headless Chromium.
class Page {
 public:
  explicit Page(const std::string& devtools_port) : ws_(ioc_) {
    Target t;
    t.port = devtools_port;
    const auto [code, body] = get(t, "/json/list");
    if (code != 200) throw std::runtime_error("no DevTools on port " + devtools_port);
    const Json list = teleop::json::parse_json(body);
    std::string url;
    for (const Json& e : list.array) {
      if (e.has("type") && e["type"].str == "page") {
        url = e["webSocketDebuggerUrl"].str;
        break;
      }
    }
    if (url.empty()) throw std::runtime_error("DevTools: no page target");
    const std::size_t path_at = url.find("/devtools/");
    if (url.rfind("ws://", 0) != 0 || path_at == std::string::npos) {
      throw std::runtime_error("DevTools: unexpected URL " + url);
    }
    tcp::resolver resolver(ioc_);
    ws_.next_layer().connect(resolver.resolve("127.0.0.1", devtools_port).begin()->endpoint());
    ws_.read_message_max(64 << 20);
    ws_.handshake("127.0.0.1:" + devtools_port, url.substr(path_at));
  }
  // Sends one command and returns its result object (events in between are skipped).
  Json call(const std::string& method, const std::string& params) {
    const int id = ++id_;
    ws_.text(true);
    ws_.write(net::buffer("{\"id\":" + std::to_string(id) + ",\"method\":\"" + method +
                          "\",\"params\":" + params + "}"));
    for (;;) {
      beast::flat_buffer buf;
      ws_.read(buf);
      const Json j = teleop::json::parse_json(beast::buffers_to_string(buf.data()));
      if (j.has("id") && static_cast<int>(j["id"].num()) == id) {
        if (j.has("error")) throw std::runtime_error("DevTools " + method + ": error");
        return j["result"];
      }
    }
  }
  // The value of a JavaScript expression on the page, as text.
  std::string eval(const std::string& expr) {
    const Json r =
        call("Runtime.evaluate", "{\"expression\":" + quote(expr) + ",\"returnByValue\":true}");
    const Json& v = r["result"];
    if (v.has("value")) {
      const Json& x = v["value"];
      if (x.type == Json::Type::kString) return x.str;
      if (x.type == Json::Type::kBool) return x.b ? "true" : "false";
      if (x.type == Json::Type::kNumber) return std::to_string(x.number);
    }
    return "";
  }
  void screenshot(const std::string& path) {
    const Json r = call("Page.captureScreenshot", "{\"format\":\"png\"}");
    const std::string& b64 = r["data"].str;
    std::string png(beast::detail::base64::decoded_size(b64.size()), '\0');
    const auto n = beast::detail::base64::decode(&png[0], b64.data(), b64.size());
    png.resize(n.first);
    std::ofstream(path, std::ios::binary) << png;
  }

  static std::string quote(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') o += '\\';
      if (c == '\n') {
        o += "\\n";
        continue;
      }
      o += c;
    }
    return o + "\"";
  }

 private:
  net::io_context ioc_;
  websocket::stream<tcp::socket> ws_;
  int id_ = 0;
};

void click(Page& p, const std::string& selector);  // below

int cmd_page(const std::string& port, const std::string& navigate, const std::string& wait_js,
             double timeout_s, const std::vector<std::string>& clicks, const std::string& js,
             const std::string& png) {
  Page p(port);
  if (!navigate.empty()) p.call("Page.navigate", "{\"url\":\"" + navigate + "\"}");
  for (const std::string& sel : clicks) click(p, sel);
  if (!wait_js.empty()) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (p.eval("Boolean(" + wait_js + ")") != "true") {
      if (std::chrono::steady_clock::now() > end) {
        teleop::log::error("teleop-ws-probe page", "'%s' not true within %.0f s%s%s",
                           wait_js.c_str(), timeout_s, js.empty() ? "" : "; --js: ",
                           js.empty() ? "" : p.eval(js).c_str());
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // polling period
    }
  }
  if (!js.empty()) std::printf("%s\n", p.eval(js).c_str());
  if (!png.empty()) p.screenshot(png);
  return 0;
}

// A point {x, y} of a JavaScript value printed with JSON.stringify (NaN when absent).
struct Pt {
  double x = NAN, y = NAN;
};
Pt point_of(const std::string& json_text) {
  Pt p;
  try {
    const Json j = teleop::json::parse_json(json_text);
    if (j.type == Json::Type::kObject && j.has("x") && j.has("y") &&
        j["x"].type == Json::Type::kNumber && j["y"].type == Json::Type::kNumber) {
      p.x = j["x"].number;
      p.y = j["y"].number;
    }
  } catch (const std::exception&) {
  }
  return p;
}
bool finite(const Pt& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Input.dispatchMouseEvent: TYPE (mousePressed, mouseMoved, mouseReleased) at viewport CSS px,
// the left button (held: buttons 1, except after the release).
void mouse(Page& p, const std::string& type, const Pt& at) {
  char params[256];
  const bool press_or_release = type != "mouseMoved";
  std::snprintf(params, sizeof params,
                "{\"type\":\"%s\",\"x\":%.3f,\"y\":%.3f,\"button\":\"left\",\"buttons\":%d%s}",
                type.c_str(), at.x, at.y, type == "mouseReleased" ? 0 : 1,
                press_or_release ? ",\"clickCount\":1" : "");
  p.call("Input.dispatchMouseEvent", params);
}

// A click on the element SELECTOR's centre (scrolled into view first), as pointer input.
void click(Page& p, const std::string& selector) {
  const std::string el = "document.querySelector(" + Page::quote(selector) + ")";
  const Pt c = point_of(p.eval("(() => { const e = " + el +
                               "; if (!e) return 'null'; e.scrollIntoView({block: 'nearest'}); "
                               "const r = e.getBoundingClientRect(); return JSON.stringify({x: "
                               "r.left + r.width / 2, y: r.top + r.height / 2}); })()"));
  if (!finite(c)) throw std::runtime_error("no element " + selector + " to click");
  mouse(p, "mousePressed", c);
  mouse(p, "mouseReleased", c);
}

// The path's waypoints "x1,y1;x2,y2;..." [m].
std::vector<Pt> parse_path(const std::string& text) {
  std::vector<Pt> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    if (item.find_first_not_of(" \t") == std::string::npos) continue;
    Pt p;
    char tail = 0;
    if (std::sscanf(item.c_str(), " %lf , %lf %c", &p.x, &p.y, &tail) != 2 || !finite(p)) {
      throw std::runtime_error("--path: '" + item + "' is not x,y (meters)");
    }
    out.push_back(p);
  }
  if (out.empty()) throw std::runtime_error("--path: no points");
  return out;
}

// drag: the master's end effector pressed at teleopDrive.ee_client, moved through the path's
// points (clientOf at each step, linear in arc length at constant speed over `seconds`), held,
// released. With `relative`, the points are offsets from the end effector's position [m] (from
// ee_client through the inverse of clientOf, which is affine). Prints one JSON line.
int cmd_drag(const std::string& port, const std::string& path_text, bool relative,
             double seconds, double hold_s, double step_ms, const std::string& png) {
  std::vector<Pt> path = parse_path(path_text);
  Page p(port);
  const Pt ee = point_of(p.eval("JSON.stringify(teleopDrive.ee_client)"));
  const Pt o = point_of(p.eval("JSON.stringify(teleopDrive.clientOf(0, 0))"));
  const Pt u = point_of(p.eval("JSON.stringify(teleopDrive.clientOf(1, 1))"));
  if (!finite(ee) || !finite(o) || !finite(u) || u.x == o.x || u.y == o.y) {
    throw std::runtime_error("the page gives no end effector (teleopDrive.ee_client, clientOf)");
  }
  const Pt ee_m{(ee.x - o.x) / (u.x - o.x), (ee.y - o.y) / (u.y - o.y)};
  if (relative) {
    for (Pt& q : path) q = Pt{ee_m.x + q.x, ee_m.y + q.y};
  }
  // The path starts where the press is: the end effector, then the waypoints.
  path.insert(path.begin(), ee_m);
  std::vector<double> s(path.size(), 0.0);  // arc length at each point
  for (std::size_t i = 1; i < path.size(); ++i) {
    s[i] = s[i - 1] + std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
  }
  const auto along = [&](double frac) {
    const double at = std::clamp(frac, 0.0, 1.0) * s.back();
    std::size_t i = 1;
    while (i + 1 < s.size() && s[i] < at) ++i;
    const double seg = s[i] - s[i - 1];
    const double a = seg > 0 ? (at - s[i - 1]) / seg : 1.0;
    return Pt{path[i - 1].x + a * (path[i].x - path[i - 1].x),
              path[i - 1].y + a * (path[i].y - path[i - 1].y)};
  };
  const std::string q_ref_before = p.eval("JSON.stringify(teleopDrive.q_ref)");
  mouse(p, "mousePressed", ee);
  const bool grabbed = p.eval("teleopDrive.dragging") == "true";
  if (!grabbed) {
    mouse(p, "mouseReleased", ee);
    teleop::log::error("teleop-ws-probe drag",
                       "the press at the end effector (%.1f, %.1f) px did not start a drag "
                       "(teleopDrive.dragging false: are the controls taken?)",
                       ee.x, ee.y);
    return 1;
  }
  std::string sent = "[";
  long n = 0;
  Pt last_px = ee;
  bool shot = false;
  const auto t0 = std::chrono::steady_clock::now();
  const auto step = std::chrono::duration<double, std::milli>(step_ms);
  for (long k = 1;; ++k) {
    std::this_thread::sleep_until(t0 + k * step);  // the ~20 ms cadence, late steps not repeated
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Pt m = along(seconds > 0 ? t / seconds : 1.0);
    char js[128];
    std::snprintf(js, sizeof js, "JSON.stringify(teleopDrive.clientOf(%.9g, %.9g))", m.x, m.y);
    const Pt px = point_of(p.eval(js));
    if (finite(px)) {
      mouse(p, "mouseMoved", px);
      last_px = px;
      char b[160];
      std::snprintf(b, sizeof b, "%s[%.3f,%.6f,%.6f,%.2f,%.2f]", n ? "," : "", t, m.x, m.y, px.x,
                    px.y);
      sent += b;
      ++n;
    }
    if (!png.empty() && !shot && t >= seconds / 2) {
      p.screenshot(png);  // mid-path: the reference's ghost ahead of the arm, the force
      shot = true;
    }
    if (t >= seconds) break;
  }
  sent += "]";
  const std::string q_ref_path_end = p.eval("JSON.stringify(teleopDrive.q_ref)");
  // The hold: the button stays down at the last point.
  std::this_thread::sleep_for(std::chrono::duration<double>(hold_s));
  mouse(p, "mouseReleased", last_px);
  const std::string q_ref = p.eval("JSON.stringify(teleopDrive.q_ref)");
  const std::string state = p.eval("JSON.stringify(teleopDrive.state)");
  const bool still = p.eval("teleopDrive.dragging") == "true";
  std::printf(
      "{\"ee_start_client\": [%.2f, %.2f], \"ee_start_m\": [%.6f, %.6f], \"path_m\": %.6f, "
      "\"seconds\": %.3f, \"hold_s\": %.3f, \"moves\": %ld, \"q_ref_before\": %s, "
      "\"q_ref_path_end\": %s, \"q_ref\": %s, \"state\": %s, \"dragging_after_release\": %s, "
      "\"sent\": %s}\n",
      ee.x, ee.y, ee_m.x, ee_m.y, s.back(), seconds, hold_s, n, q_ref_before.c_str(),
      q_ref_path_end.c_str(), q_ref.c_str(), state.c_str(), still ? "true" : "false",
      sent.c_str());
  return n > 0 && !still ? 0 : 1;
}

int cmd_compare(const std::string& frames, const std::string& recording, double tol,
                teleop::Side side) {
  const teleop::recording::Contents c = teleop::recording::read(recording);
  const double h = c.header.step_s;
  std::map<long long, const teleop::recording::StepRecord*> by_step;
  for (const auto& s : c.steps) by_step[std::llround(s.t / h)] = &s;
  std::ifstream in(frames);
  std::string line;
  long compared = 0, missing = 0, over = 0;
  double worst = 0.0, worst_t = 0.0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() < 6) continue;
    long long seq = 0;
    try {
      seq = std::stoll(f[2]);
    } catch (const std::exception&) {
      continue;  // not a point
    }
    const auto it = by_step.find(seq);
    if (it == by_step.end()) {
      ++missing;
      continue;
    }
    const auto& qs = it->second->of(side).q;
    const std::size_t dof =
        std::min<std::size_t>(static_cast<std::size_t>(c.header.dof), f.size() - 5);
    for (std::size_t j = 0; j < dof; ++j) {
      const double d = std::abs(std::stod(f[3 + j]) - qs[j]);
      if (d > worst) {
        worst = d;
        worst_t = it->second->t;
      }
      if (d > tol) ++over;
    }
    ++compared;
  }
  std::printf(
      "{\"points\": %ld, \"not_in_recording\": %ld, \"tol_rad\": %g, \"max_abs_diff_rad\": %.3g, "
      "\"at_t_s\": %.3f, \"over_tol\": %ld}\n",
      compared, missing, tol, worst, worst_t, over);
  return compared > 0 && over == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"teleop-ws-probe: a test client of teleop-monitor"};
  app.require_subcommand(1);
  Target t;
  std::string path = "/frame.json", frames_out, frames, recording;
  std::vector<std::string> expect;
  double timeout_s = 20, seconds = 5, tol = 0.05;
  int clients = 1, stalled = 0;
  auto* g = app.add_subcommand("get", "one HTTP GET");
  auto* w = app.add_subcommand("wait", "poll /frame.json until KEY=VALUE holds");
  auto* wa = app.add_subcommand("watch", "WebSocket clients, some of them stalled");
  auto* cmp = app.add_subcommand("compare", "frames against the slave's recording");
  auto* pg = app.add_subcommand("page", "drive a headless Chromium (DevTools protocol)");
  auto* bf = app.add_subcommand("backfill", "a new WebSocket client's first message");
  std::string bf_out;
  bf->add_option("--out", bf_out, "write the message here");
  std::string devtools, navigate, wait_js, js, png;
  pg->add_option("--devtools", devtools, "Chromium's --remote-debugging-port")->required();
  pg->add_option("--navigate", navigate, "open this URL first");
  pg->add_option("--wait-js", wait_js, "wait until this JavaScript expression is true");
  pg->add_option("--timeout", timeout_s, "seconds");
  std::vector<std::string> clicks;
  pg->add_option("--click", clicks,
                 "first click this element (CSS selector; its centre, Input.dispatchMouseEvent; "
                 "repeatable, in order), then wait");
  pg->add_option("--js", js, "print this JavaScript expression's value");
  pg->add_option("--screenshot", png, "write a PNG of the page");
  auto* dr = app.add_subcommand("drag", "drag the master's end effector on the page (DevTools)");
  std::string drag_path, drag_png;
  bool drag_relative = false;
  double drag_seconds = 10, drag_hold = 0, drag_step_ms = 20;
  dr->add_option("--devtools", devtools, "Chromium's --remote-debugging-port")->required();
  dr->add_option("--path", drag_path, "waypoints \"x1,y1;x2,y2;...\" in the arm's plane [m]")
      ->required();
  dr->add_flag("--relative", drag_relative, "the waypoints are offsets from the end effector");
  dr->add_option("--seconds", drag_seconds, "the whole path's duration")
      ->check(CLI::NonNegativeNumber);
  dr->add_option("--hold", drag_hold, "seconds held at the last point before the release")
      ->check(CLI::NonNegativeNumber);
  dr->add_option("--step-ms", drag_step_ms, "between mouseMoved events")->check(CLI::Range(1.0, 1000.0));
  dr->add_option("--screenshot", drag_png, "a PNG of the page half-way along the path");
  for (auto* s : {g, w, wa, bf}) {
    s->add_option("--host", t.host, "monitor address");
    s->add_option("--port", t.port, "monitor port")->required();
  }
  g->add_option("--path", path, "path");
  w->add_option("--expect", expect, "KEY=VALUE (dotted key)")->required();
  w->add_option("--timeout", timeout_s, "seconds");
  wa->add_option("--clients", clients, "reading clients");
  wa->add_option("--stalled", stalled, "clients that stop reading");
  wa->add_option("--seconds", seconds, "how long");
  wa->add_option("--frames-out", frames_out, "client 0's frames as CSV");
  cmp->add_option("--frames", frames, "CSV from watch")->required();
  cmp->add_option("--recording", recording, "the slave's recording.mcap")->required();
  cmp->add_option("--tol", tol, "tolerance [rad]");
  std::string cmp_side = "slave";
  cmp->add_option("--side", cmp_side, "whose q the CSV holds (and whose recording it is)")
      ->check(CLI::IsMember({"slave", "master"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (*g) {
    const auto [code, body] = get(t, path);
    std::printf("%s", body.c_str());
    return code == 200 ? 0 : 1;
  }
  if (*w) return cmd_wait(t, expect, timeout_s);
  if (*wa) return cmd_watch(t, clients, stalled, seconds, frames_out);
  if (*bf) return cmd_backfill(t, bf_out);
  if (*dr) {
    try {
      return cmd_drag(devtools, drag_path, drag_relative, drag_seconds, drag_hold, drag_step_ms,
                      drag_png);
    } catch (const std::exception& e) {
      teleop::log::error("teleop-ws-probe drag", "%s", e.what());
      return 1;
    }
  }
  if (*pg) {
    try {
      return cmd_page(devtools, navigate, wait_js, timeout_s, clicks, js, png);
    } catch (const std::exception& e) {
      teleop::log::error("teleop-ws-probe page", "%s", e.what());
      return 1;
    }
  }
  return cmd_compare(frames, recording, tol,
                     cmp_side == "master" ? teleop::Side::kMaster : teleop::Side::kSlave);
}
