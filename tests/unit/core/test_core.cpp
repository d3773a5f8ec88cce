// The generic pieces of common/core, each against values worked by hand: the quantile rank rule,
// the JSON writer, the CSV reader, time conversions, the SPSC ring and the latest-value mailbox
// (the last two also across two threads).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "teleop/core/csv.hpp"
#include "teleop/core/json.hpp"
#include "teleop/core/json_writer.hpp"
#include "teleop/core/mailbox.hpp"
#include "teleop/core/quantile.hpp"
#include "teleop/core/spsc_ring.hpp"
#include "teleop/core/time.hpp"

namespace teleop {
namespace {

TEST(Quantile, NearestRankIsTheCeilQnThSmallest) {
  const std::vector<double> v = {4, 1, 3, 2};
  EXPECT_EQ(quantile(v, 0.5), 2);   // ceil(2) = 2nd
  EXPECT_EQ(quantile(v, 0.51), 3);  // ceil(2.04) = 3rd
  EXPECT_EQ(quantile(v, 1.0), 4);
  EXPECT_EQ(quantile(v, 0.0), 1);
  std::vector<double> hundred;
  for (int k = 1; k <= 100; ++k) hundred.push_back(k);
  EXPECT_EQ(quantile(hundred, 0.99), 99);
  EXPECT_EQ(quantile(hundred, 0.5), 50);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_EQ(quantile({NAN, 5.0, NAN}, 0.5), 5.0) << "unknown values are left out";
  const Percentiles p = percentiles(hundred);
  EXPECT_EQ(p.p50, 50);
  EXPECT_EQ(p.p99, 99);
  EXPECT_EQ(p.max, 100);
}

TEST(JsonWriter, NumbersStringsAndObjectsReadBack) {
  EXPECT_EQ(json::number(0.1), "0.1");
  EXPECT_EQ(json::number(1.0 / 3.0), "0.3333333333");
  EXPECT_EQ(json::number(NAN), "null");
  EXPECT_EQ(json::number(-INFINITY), "null");
  EXPECT_EQ(json::quoted("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
  json::Object inner;
  inner.num("p50", 1.5).num("p99", NAN);
  json::Object top(/*multiline=*/true);
  top.str("side", "master").integer("steps", -3).uinteger("n", 7).boolean("ok", true).object("d",
                                                                                            inner);
  const std::string text = top.text();
  EXPECT_EQ(text,
            "{\n  \"side\": \"master\",\n  \"steps\": -3,\n  \"n\": 7,\n  \"ok\": true,\n"
            "  \"d\": {\"p50\": 1.5, \"p99\": null}\n}\n");
  const json::Json j = json::JsonParser(text).parse();
  EXPECT_EQ(j["d"]["p50"].num(), 1.5);
  EXPECT_EQ(j["d"]["p99"].type, json::Json::Type::kNull);
}

TEST(Csv, ReadsNumbersAndNamesTheLineOfAnError) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("teleop-csv-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.csv").string(), bad = (dir / "bad.csv").string();
  std::ofstream(good) << "t,dTm,x\n0,nan,1.5\n0.001,0.25,-2e-3\n";
  std::ofstream(bad) << "t,x\n0,1\n0.001,abc\n";
  const csv::Table t = csv::read(good);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.column("x"), 2u);
  EXPECT_TRUE(std::isnan(t.rows[0][1]));
  EXPECT_EQ(t.rows[1][2], -2e-3);
  EXPECT_THROW(t.column("y"), std::runtime_error);
  try {
    csv::read(bad);
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3: 'abc' is not a number"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Time, ConversionsRoundTripAndClocksAdvance) {
  const timespec ts = to_timespec(12 * kNsPerS + 345);
  EXPECT_EQ(ts.tv_sec, 12);
  EXPECT_EQ(ts.tv_nsec, 345);
  EXPECT_EQ(to_ns(ts), 12 * kNsPerS + 345);
  const std::int64_t a = mono_ns(), b = mono_ns();
  EXPECT_LE(a, b);
  EXPECT_GT(realtime_ns(), 1'600'000'000LL * kNsPerS);  // after 2020
}

TEST(SpscRing, FifoUpToCapacityThenFullAndAcrossThreads) {
  SpscRing<int> ring(3);  // rounded up to 4
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(ring.push(k));
  EXPECT_FALSE(ring.push(4)) << "full";
  int out[8];
  ASSERT_EQ(ring.pop(out, 8), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(out[k], k);
  // One producer, one consumer: every value once, in order.
  SpscRing<std::uint64_t> r(64);
  constexpr std::uint64_t kN = 200000;
  std::thread producer([&] {
    for (std::uint64_t k = 0; k < kN;)
      if (r.push(k)) ++k;
  });
  std::uint64_t next = 0, buf[16];
  bool in_order = true;
  while (next < kN) {
    const std::size_t n = r.pop(buf, 16);
    for (std::size_t i = 0; i < n; ++i) in_order = in_order && buf[i] == next++;
  }
  producer.join();
  EXPECT_TRUE(in_order);
}

TEST(Mailbox, TheReaderGetsTheNewestCompleteValueOnce) {
  struct Pair {
    std::uint64_t a = 0, b = 0;  // always written equal: a torn read would differ
  };
  Mailbox<Pair> box;
  Pair p;
  EXPECT_FALSE(box.read(p)) << "nothing written yet";
  box.write({1, 1});
  box.write({2, 2});
  ASSERT_TRUE(box.read(p));
  EXPECT_EQ(p.a, 2u) << "the newest";
  EXPECT_FALSE(box.read(p)) << "each value once";
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t k = 3; k < 300000; ++k) box.write({k, k});
    done = true;
  });
  std::uint64_t last = 2, torn = 0, backwards = 0;
  while (!done.load()) {
    if (box.read(p)) {
      torn += p.a != p.b;
      backwards += p.a <= last;
      last = p.a;
    }
  }
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
}

}  // namespace
}  // namespace teleop
