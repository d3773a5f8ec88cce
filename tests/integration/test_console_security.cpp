// DDS-Security on the operator's path (teleop_operator, console.hpp): with the credentials of
// deploy/security/make-pki.sh, a ConsoleWriter with the `operator` identity drives the master's
// ConsoleReader (master identity); the read-only `monitor` identity cannot (its writer is refused
// locally, and a monitor that forges a permissions document allowing teleop_operator is refused
// by the master: never matched); a console without security is refused as unauthenticated: never
// matched. The counts are the master's ConsoleCounters, printed for docs/security.md.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dds_env.hpp"
#include "teleop/core/log.hpp"
#include "teleop/core/time.hpp"
#include "teleop/transport/console.hpp"
#include "teleop/transport/security.hpp"
#include "teleopPubSubTypes.h"

namespace teleop::transport {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
namespace frtps = eprosima::fastrtps::rtps;
using namespace std::chrono_literals;

// Fast DDS numbers the participants of a process on from 0 and never reuses a number, and the
// initial peer 127.0.0.1 reaches the participant ids 0-3 only: hence one master for the whole
// suite (id 0), the raw participants with id 3, so that every console this suite makes
// (ConsoleWriter: an automatic id) stays within reach. Counts are deltas.
int console_domain() { return teleop::testing::domain_id(0, 2); }

// ---------------------------------------------------------------------------------------------
// Credentials: one PKI made by the script (master, slave, monitor, operator), and a forged
// permissions document for the monitor's subject allowing it to publish teleop_operator, signed
// (with a governance) by a permissions CA of a second, unrelated PKI.

struct Pki {
  std::string good;    // make-pki.sh OUT
  std::string forged;  // permissions_ca.pem, governance.smime, permissions.smime (forged grant)
};

Pki& pki() {
  static Pki p;
  return p;
}

bool run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  if (rc != 0) log::plain("failed (%d): %s", rc, cmd.c_str());
  return rc == 0;
}

// Made once per build tree (about 3 s of openssl), remade when make-pki.sh is newer or it is a
// week old; made in a private directory and renamed into place (parallel test processes).
class PkiEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    namespace fs = std::filesystem;
    const std::string script = std::string(TELEOP_SOURCE_DIR) + "/deploy/security/make-pki.sh";
    const std::string root =
        std::string(TELEOP_BINARY_DIR) + "/tests/integration/console-security-pki";
    pki().good = root + "/good";
    pki().forged = root + "/forged";
    if (fresh(root, script)) return;
    const std::string tmp = root + ".tmp-" + std::to_string(getpid());
    fs::remove_all(tmp);
    fs::create_directories(tmp + "/forged");
    const std::string good = tmp + "/good", other = tmp + "/other", forged = tmp + "/forged";
    if (!run("bash '" + script + "' '" + good + "' >'" + good + ".log' 2>&1") ||
        !run("bash '" + script + "' '" + other + "' >'" + other + ".log' 2>&1") ||
        !forge(good, other, forged)) {
      std::abort();
    }
    std::ofstream(tmp + "/stamp").put('\n');
    std::error_code ec;
    if (!fresh(root, script)) fs::remove_all(root, ec);
    fs::rename(tmp, root, ec);
    if (ec) fs::remove_all(tmp, ec);  // another process put one there first
    if (!fresh(root, script)) {
      log::plain("no usable credentials in %s", root.c_str());
      std::abort();
    }
  }

 private:
  static bool fresh(const std::string& root, const std::string& script) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto stamp = fs::last_write_time(root + "/stamp", ec);
    if (ec || !fs::exists(root + "/good/hosts/operator/permissions.smime", ec) ||
        !fs::exists(root + "/forged/permissions.smime", ec))
      return false;
    const auto made = fs::last_write_time(script, ec);
    if (ec || made > stamp) return false;
    return fs::file_time_type::clock::now() - stamp < std::chrono::hours(24 * 7);
  }

  // The monitor's subject granted publish on teleop_operator, signed by `other`'s permissions CA
  // (with `other`'s governance): what a monitor would need to pass its own local checks.
  static bool forge(const std::string& good, const std::string& other, const std::string& out) {
    const std::string subject_file = out + "/subject";
    if (!run("openssl x509 -in '" + good + "/monitor.pem' -noout -subject -nameopt RFC2253 | " +
             "sed -e 's/^subject=//' -e 's/^ *//' >'" + subject_file + "'"))
      return false;
    std::string subject;
    std::getline(std::ifstream(subject_file), subject);
    {
      std::ofstream x(out + "/permissions.xml");
      x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<dds><permissions>\n"
           "<grant name=\"forged_monitor\"><subject_name>"
        << subject
        << "</subject_name>\n<validity><not_before>2000-01-01T00:00:00</not_before>"
           "<not_after>2099-01-01T00:00:00</not_after></validity>\n"
           "<allow_rule><domains><id_range><min>0</min><max>232</max></id_range></domains>\n"
           "<publish><topics><topic>teleop_*</topic></topics></publish>\n"
           "<subscribe><topics><topic>teleop_*</topic></topics></subscribe></allow_rule>\n"
           "<default>DENY</default></grant>\n</permissions></dds>\n";
    }
    return run("openssl smime -sign -text -in '" + out + "/permissions.xml' -out '" + out +
               "/permissions.smime' -signer '" + other + "/permissions_ca.pem' -inkey '" + other +
               "/permissions_ca.key' 2>/dev/null") &&
           run("cp '" + other + "/permissions_ca.pem' '" + other + "/governance.smime' '" + out +
               "/'");
  }
};

[[maybe_unused]] const auto* const kPkiEnv =
    ::testing::AddGlobalTestEnvironment(new PkiEnvironment);

// ---------------------------------------------------------------------------------------------

ConsoleOptions console_options(const std::string& host, const std::string& identity) {
  ConsoleOptions o;
  o.domain = console_domain();
  o.peers = {"127.0.0.1"};
  o.interfaces = {"127.0.0.1"};
  if (!host.empty()) {
    o.security.enabled = true;
    o.security.dir = pki().good + "/hosts/" + host;  // what that host gets
    o.security.identity = identity;
  }
  return o;
}

/// What the master's console participant sees of others (set on it from outside the
/// ConsoleReader, found by name; participant-level callbacks only, StatusMask::none()): per remote
/// participant, its discovery and authentication events in order.
struct Witness : dds::DomainParticipantListener {
  std::mutex mu;
  std::map<frtps::GuidPrefix_t, std::vector<std::string>> events;
  void on_participant_discovery(dds::DomainParticipant*,
                                frtps::ParticipantDiscoveryInfo&& info) override {
    using I = frtps::ParticipantDiscoveryInfo;
    const char* what = info.status == I::DISCOVERED_PARTICIPANT    ? "discovered"
                       : info.status == I::CHANGED_QOS_PARTICIPANT ? "changed"
                       : info.status == I::REMOVED_PARTICIPANT     ? "removed"
                                                                   : "dropped";
    std::lock_guard<std::mutex> lock(mu);
    events[info.info.m_guid.guidPrefix].emplace_back(what);
  }
  void onParticipantAuthentication(dds::DomainParticipant*,
                                   frtps::ParticipantAuthenticationInfo&& info) override {
    std::lock_guard<std::mutex> lock(mu);
    events[info.guid.guidPrefix].emplace_back(
        info.status == frtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT
            ? "authorized"
            : "unauthorized");
  }
  /// The events of one participant, "none" if there were none.
  std::string of(const frtps::GuidPrefix_t& p) {
    std::lock_guard<std::mutex> lock(mu);
    const auto it = events.find(p);
    if (it == events.end()) return "no discovery or authentication event";
    std::string s;
    for (const std::string& e : it->second) s += (s.empty() ? "" : ", ") + e;
    return s;
  }
  bool has(const frtps::GuidPrefix_t& p, const std::string& event) {
    std::lock_guard<std::mutex> lock(mu);
    const auto it = events.find(p);
    if (it == events.end()) return false;
    for (const std::string& e : it->second) {
      if (e == event) return true;
    }
    return false;
  }
};

/// The participants of this process in the console's domain named `name` (ConsoleWriter's:
/// "teleop-console", ConsoleReader's: "teleop-master-console"; a raw participant whose creation
/// failed may stay listed, unnamed).
std::vector<dds::DomainParticipant*> participants_named(const std::string& name) {
  std::vector<dds::DomainParticipant*> out;
  for (dds::DomainParticipant* p :
       dds::DomainParticipantFactory::get_instance()->lookup_participants(console_domain())) {
    if (p->get_qos().name() == name) out.push_back(p);
  }
  return out;
}

/// The master's console reader with the master's identity, and a Witness on its participant.
struct Master {
  Witness witness;
  ConsoleReader reader{console_options("master", ""), 2};
  dds::DomainParticipant* participant = nullptr;
  Master() {
    const auto found = participants_named("teleop-master-console");
    if (found.size() == 1) participant = found.front();
    if (participant) participant->set_listener(&witness, dds::StatusMask::none());
  }
  ~Master() {
    if (participant) participant->set_listener(nullptr, dds::StatusMask::none());
  }
};

void print(const char* who, const ConsoleCounters& c) {
  std::printf(
      "[%s] master's ConsoleCounters: received %llu, accepted %llu, foreign %llu, invalid "
      "%llu, writers %d, pinned %s\n",
      who, static_cast<unsigned long long>(c.received), static_cast<unsigned long long>(c.accepted),
      static_cast<unsigned long long>(c.foreign), static_cast<unsigned long long>(c.invalid),
      c.writers, c.pinned ? "yes" : "no");
  std::fflush(stdout);
}

bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return done();
}

/// A valid input for a 2-dof master (engaged), as a console sends it.
teleop::OperatorInput input(std::uint64_t seq) {
  teleop::OperatorInput in;
  in.seq(seq);
  in.t_send_ns(teleop::realtime_ns());
  in.flags(kInputEngaged);
  in.dof(2);
  in.q_ref()[0] = 0.25;
  in.q_ref()[1] = -0.25;
  return in;
}

/// A raw Fast DDS participant (UDPv4 on loopback, initial peer 127.0.0.1) with OperatorInput
/// registered, its QoS given (security properties or none).
struct Raw {
  dds::DomainParticipant* p = nullptr;
  dds::Publisher* pub = nullptr;
  explicit Raw(dds::DomainParticipantQos q) {
    q.wire_protocol().participant_id = 3;
    frtps::Locator_t peer;
    frtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    q.wire_protocol().builtin.initialPeersList.push_back(peer);
    auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    q.transport().use_builtin_transports = false;
    q.transport().user_transports.push_back(udp);
    p = dds::DomainParticipantFactory::get_instance()->create_participant(console_domain(), q);
    if (!p) return;
    dds::TypeSupport t(new teleop::OperatorInputPubSubType());
    t.register_type(p);
    pub = p->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  }
  ~Raw() {
    if (!p) return;
    p->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(p);
  }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;

  /// A writer on teleop_operator with the console's QoS; nullptr when refused.
  dds::DataWriter* writer() {
    dds::Topic* t =
        p->create_topic(kOperatorTopic, "teleop::OperatorInput", dds::TOPIC_QOS_DEFAULT);
    if (!t) return nullptr;
    dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    wq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 1;
    wq.data_sharing().off();
    return pub->create_datawriter(t, wq);
  }
};

void set_property(dds::DomainParticipantQos& q, const std::string& name, const std::string& v) {
  for (auto& p : q.properties().properties()) {
    if (p.name() == name) {
      p.value() = v;
      return;
    }
  }
  q.properties().properties().emplace_back(name, v);
}

/// Publishes `n` valid inputs through `w`, 5 ms apart (n * 5 ms: longer than discovery and the
/// authentication handshake on loopback); returns how many write() calls succeeded.
std::uint64_t drive(dds::DataWriter* w, std::uint64_t n) {
  std::uint64_t ok = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    teleop::OperatorInput in = input(k);
    ok += w->write(&in) ? 1 : 0;
    std::this_thread::sleep_for(5ms);
  }
  return ok;
}

class ConsoleSecurity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    teleop::testing::disable_intraprocess();
    master_ = new Master;
  }
  static void TearDownTestSuite() {
    delete master_;
    master_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(master_->participant, nullptr) << "the master's console participant not found";
    // The previous test's console gone: nothing matched, nothing pinned.
    ASSERT_TRUE(wait_for([] { return master_->reader.counters().writers == 0; }, 10s));
    base_ = master_->reader.counters();
  }
  /// The master's counters since this test began (writers and pinned as they are now).
  static ConsoleCounters since(const ConsoleCounters& base) {
    ConsoleCounters c = master_->reader.counters();
    c.received -= base.received;
    c.accepted -= base.accepted;
    c.foreign -= base.foreign;
    c.invalid -= base.invalid;
    return c;
  }
  static inline Master* master_ = nullptr;
  ConsoleCounters base_;
};

TEST_F(ConsoleSecurity, OperatorIdentityDrivesTheMaster) {
  Master& master = *master_;
  ConsoleWriter console(console_options("operator", ""));  // identity "operator" by default
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_for([&] { return console.matched() >= 1 && since(base_).writers >= 1; }, 20s))
      << "the operator's console never matched the master (writer matched " << console.matched()
      << ", master's writers " << since(base_).writers << ")";
  const double match_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  constexpr int kN = 400;
  const double q[2] = {0.25, -0.25};
  for (int k = 0; k < kN; ++k) {
    console.publish(q, 2, kInputEngaged);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(300ms);
  const ConsoleCounters c = since(base_);
  const auto consoles = participants_named("teleop-console");
  ASSERT_EQ(consoles.size(), 1u);
  const std::string seen = master.witness.of(consoles.front()->guid().guidPrefix);
  const bool authorized = master.witness.has(consoles.front()->guid().guidPrefix, "authorized");
  std::printf(
      "[operator] authenticated and matched after %.0f ms; published %llu; the master's "
      "participant: %s\n",
      match_ms, static_cast<unsigned long long>(console.published()), seen.c_str());
  print("operator", c);
  OperatorSample got;
  ASSERT_TRUE(master.reader.inbox().read(got)) << "nothing in the master's mailbox";
  EXPECT_EQ(got.q_ref[0], 0.25);
  EXPECT_EQ(got.flags, kInputEngaged);
  EXPECT_GE(c.accepted, static_cast<std::uint64_t>(kN) * 9 / 10);
  EXPECT_TRUE(c.pinned);
  EXPECT_EQ(c.writers, 1);
  EXPECT_TRUE(authorized) << "the master's participant never reported the operator authorized";
  EXPECT_EQ(c.foreign, 0u);
  EXPECT_EQ(c.invalid, 0u);
}

TEST_F(ConsoleSecurity, MonitorIdentityCannotDrive) {
  Master& master = *master_;

  // 1. The product's ConsoleWriter with the monitor's bundle: Fast DDS's local access control
  // refuses the writer (the monitor's grant publishes nothing).
  std::string refusal;
  try {
    ConsoleWriter console(console_options("monitor", "monitor"));
  } catch (const std::runtime_error& e) {
    refusal = e.what();
  }
  std::printf("[monitor] ConsoleWriter: %s\n",
              refusal.empty() ? "CREATED" : ("refused: " + refusal).c_str());
  EXPECT_NE(refusal.find("create_datawriter"), std::string::npos)
      << "a ConsoleWriter with the monitor's identity was not refused at create_datawriter";
  EXPECT_NE(refusal.find("'monitor'"), std::string::npos)
      << "the refusal does not name the identity";

  // 2. A raw participant with the monitor's real credentials: it joins (a valid identity), its
  // writer on teleop_operator is refused locally.
  {
    dds::DomainParticipantQos q = dds::PARTICIPANT_QOS_DEFAULT;
    apply_security(SecurityOptions{true, pki().good + "/hosts/monitor", "monitor"}, "monitor", q);
    Raw raw(q);
    ASSERT_NE(raw.p, nullptr) << "the monitor's identity must be able to join";
    dds::DataWriter* w = raw.writer();
    std::printf("[monitor, raw participant] writer on teleop_operator: %s\n",
                w ? "CREATED" : "refused locally");
    EXPECT_EQ(w, nullptr);
  }

  // 2b. The monitor's certificate with a forged permissions document allowing teleop_*, signed
  // with a governance by a permissions CA of its own: it passes its local checks and publishes;
  // the master must refuse its permissions and never match its writer.
  dds::DomainParticipantQos q = dds::PARTICIPANT_QOS_DEFAULT;
  apply_security(SecurityOptions{true, pki().good + "/hosts/monitor", "monitor"}, "monitor", q);
  set_property(q, "dds.sec.access.builtin.Access-Permissions.permissions_ca",
               "file://" + pki().forged + "/permissions_ca.pem");
  set_property(q, "dds.sec.access.builtin.Access-Permissions.governance",
               "file://" + pki().forged + "/governance.smime");
  set_property(q, "dds.sec.access.builtin.Access-Permissions.permissions",
               "file://" + pki().forged + "/permissions.smime");
  Raw forged(q);
  ASSERT_NE(forged.p, nullptr) << "the forged participant could not be created";
  dds::DataWriter* w = forged.writer();
  ASSERT_NE(w, nullptr) << "the forged permissions should pass the monitor's local check";
  const ConsoleCounters before = since(base_);
  constexpr std::uint64_t kN = 600;  // 3 s
  const std::uint64_t ok = drive(w, kN);
  std::this_thread::sleep_for(300ms);
  dds::PublicationMatchedStatus pm{};
  w->get_publication_matched_status(pm);
  const ConsoleCounters c = since(base_);
  std::printf(
      "[monitor, forged permissions] wrote %llu inputs (write ok %llu), its writer matched %d; "
      "the master's participant: %s\n",
      static_cast<unsigned long long>(kN), static_cast<unsigned long long>(ok), pm.total_count,
      master.witness.of(forged.p->guid().guidPrefix).c_str());
  std::printf(
      "[monitor] participants of this process in the domain: %zu (%zu named)\n",
      dds::DomainParticipantFactory::get_instance()->lookup_participants(console_domain()).size(),
      participants_named("teleop-master-console").size());
  print("monitor, forged permissions", c);
  EXPECT_EQ(pm.total_count, 0) << "the forged monitor's writer matched the master's reader";
  // Not asserted: whether the master's participant reports it "authorized" first (its
  // certificate is from the right CA, so the authentication handshake succeeds; the permissions
  // check that fails runs beside that notification, in either order) before "removed".
  EXPECT_EQ(c.received, before.received);
  EXPECT_EQ(c.accepted, 0u);
  EXPECT_EQ(c.writers, 0);
  EXPECT_FALSE(c.pinned);
}

TEST_F(ConsoleSecurity, ConsoleWithoutIdentityIsNeverMatched) {
  Master& master = *master_;
  // The product's ConsoleWriter with security off (a console started without --security-dir).
  ConsoleWriter console(console_options("", ""));
  const auto consoles = participants_named("teleop-console");
  ASSERT_EQ(consoles.size(), 1u);
  const double q[2] = {0.25, -0.25};
  constexpr int kN = 600;  // 3 s
  for (int k = 0; k < kN; ++k) {
    console.publish(q, 2, kInputEngaged);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(300ms);
  // What the master's participant made of the console's participant: Fast DDS sees its
  // announcement (participant discovery is in clear) and refuses it as unauthenticated.
  const frtps::GuidPrefix_t prefix = consoles.front()->guid().guidPrefix;
  const std::string seen = master.witness.of(prefix);
  const ConsoleCounters c = since(base_);
  std::printf(
      "[no identity] published %llu inputs, its writer matched %d; the master's "
      "participant: %s\n",
      static_cast<unsigned long long>(console.published()), console.matched(), seen.c_str());
  print("no identity", c);
  EXPECT_EQ(console.matched(), 0);
  // The two did reach each other (else the test would show nothing): the master heard the
  // console's announcement, and refused it.
  EXPECT_TRUE(master.witness.has(prefix, "discovered"))
      << "the master never heard the console's announcements: the test shows nothing";
  EXPECT_FALSE(master.witness.has(prefix, "authorized"))
      << "the secured master authorized an unsecured console";
  EXPECT_EQ(c.received, 0u);
  EXPECT_EQ(c.accepted, 0u);
  EXPECT_EQ(c.writers, 0);
  EXPECT_FALSE(c.pinned);
}

TEST_F(ConsoleSecurity, OnlyTheMasterMayReadTheConsole) {
  // A master whose permissions do not cover teleop_operator (here: the other identities' grants,
  // as a master with permissions made before the console existed) is refused locally, and the
  // error names the identity and make-pki.sh.
  for (const char* who : {"slave", "monitor", "operator"}) {
    std::string refusal;
    try {
      ConsoleReader reader(console_options(who, who), 2);
    } catch (const std::runtime_error& e) {
      refusal = e.what();
    }
    std::printf("[%s as the console's reader] %s\n", who,
                refusal.empty() ? "CREATED" : ("refused: " + refusal).c_str());
    EXPECT_NE(refusal.find("create_datareader"), std::string::npos) << who;
    EXPECT_NE(refusal.find(std::string("'") + who + "'"), std::string::npos) << who;
    EXPECT_NE(refusal.find("make-pki.sh"), std::string::npos) << who;
  }
}

TEST_F(ConsoleSecurity, MonitorWithTheOperatorsPermissionsCannotJoin) {
  // The monitor's certificate with the operator's permissions document (validly signed; it
  // travels in clear in the operator's authentication handshake): its grant is for another
  // subject. Refused locally (no grant for the monitor's subject) or, if created, never matched.
  {
    dds::DomainParticipantQos q = dds::PARTICIPANT_QOS_DEFAULT;
    apply_security(SecurityOptions{true, pki().good + "/hosts/monitor", "monitor"}, "monitor", q);
    set_property(q, "dds.sec.access.builtin.Access-Permissions.permissions",
                 "file://" + pki().good + "/hosts/operator/permissions.smime");
    Raw raw(q);
    dds::DataWriter* w = raw.p ? raw.writer() : nullptr;
    std::printf("[monitor with the operator's permissions] participant %s, writer %s\n",
                raw.p ? "CREATED" : "refused locally", w ? "CREATED" : "none");
    if (w) {
      drive(w, 400);
      dds::PublicationMatchedStatus pm{};
      w->get_publication_matched_status(pm);
      std::printf("[monitor with the operator's permissions] writer matched %d\n", pm.total_count);
      EXPECT_EQ(pm.total_count, 0);
    }
    print("monitor with the operator's permissions", since(base_));
    EXPECT_EQ(since(base_).accepted, 0u);
  }
}

}  // namespace
}  // namespace teleop::transport
