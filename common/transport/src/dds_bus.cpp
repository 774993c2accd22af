#include "coopnav/transport/dds_bus.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/TransportDescriptorInterface.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>

#include <atomic>
#include <fastrtps/utils/IPLocator.h>

#include "Liveliness.h"
#include "LivelinessPubSubTypes.h"
#include "coopnav/transport/dds_types.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace coopnav::transport {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;

DdsConfig parse_qos_argument(const std::string& arg) {
  DdsConfig c;
  const auto colon = arg.rfind(':');
  if (colon == std::string::npos) {
    c.profiles_file = arg;
  } else {
    c.profiles_file = arg.substr(0, colon);
    c.profile = arg.substr(colon + 1);
  }
  if (c.profiles_file.empty()) c.profiles_file = default_profiles_file();
  if (c.profile.empty()) c.profile = "default";
  return c;
}

void check_team_name(const std::string& team) {
  if (team.empty()) return;
  const bool ok = team.size() <= 64 && std::all_of(team.begin(), team.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '_' || ch == '-';
  });
  if (!ok) {
    throw std::invalid_argument("team name '" + team + "': use 1 to 64 characters of A-Z a-z 0-9 . _ -");
  }
}

std::string default_profiles_file() {
  if (const char* dir = std::getenv("COOPNAV_QOS_DIR")) {
    return (std::filesystem::path(dir) / "profiles.xml").string();
  }
#ifdef COOPNAV_QOS_DIR_DEFAULT
  return (std::filesystem::path(COOPNAV_QOS_DIR_DEFAULT) / "profiles.xml").string();
#else
  return "configs/qos/profiles.xml";
#endif
}

namespace {

std::string locator_string(const rtps::Locator_t& l) {
  std::ostringstream os;
  switch (l.kind) {
    case LOCATOR_KIND_UDPv4: os << "UDPv4:"; break;
    case LOCATOR_KIND_UDPv6: os << "UDPv6:"; break;
    case LOCATOR_KIND_TCPv4: os << "TCPv4:"; break;
    case LOCATOR_KIND_TCPv6: os << "TCPv6:"; break;
    case LOCATOR_KIND_SHM: os << "SHM:"; break;
    default: os << "KIND" << l.kind << ":"; break;
  }
  if (l.kind == LOCATOR_KIND_UDPv4 || l.kind == LOCATOR_KIND_TCPv4) {
    os << int(l.address[12]) << "." << int(l.address[13]) << "." << int(l.address[14]) << "."
       << int(l.address[15]);
  } else {
    os << rtps::IPLocator::toIPv6string(l);
  }
  os << ":" << l.port;
  return os.str();
}

// The participant's user data that names its team: "coopnav-team=<team>" (empty user data: no team).
std::vector<rtps::octet> team_user_data(const std::string& team) {
  if (team.empty()) return {};
  const std::string s = "coopnav-team=" + team;
  return std::vector<rtps::octet>(s.begin(), s.end());
}

rtps::Locator_t udp_locator(const std::string& address) {
  rtps::Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  if (!rtps::IPLocator::setIPv4(l, address)) {
    throw std::runtime_error("not an IPv4 address: '" + address + "'");
  }
  return l;
}

// Namespace deployment: one interface, an explicit unicast peer list.
void apply_address_overrides(const DdsConfig& config, dds::DomainParticipantQos& qos) {
  if (!config.interface_address.empty()) {
    for (auto& t : qos.transport().user_transports) {
      if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
        udp->interfaceWhiteList = {config.interface_address};
      }
    }
    auto& builtin = qos.wire_protocol().builtin;
    builtin.metatrafficUnicastLocatorList.clear();
    builtin.metatrafficUnicastLocatorList.push_back(udp_locator(config.interface_address));
    qos.wire_protocol().default_unicast_locator_list.clear();
    qos.wire_protocol().default_unicast_locator_list.push_back(udp_locator(config.interface_address));
  }
  if (!config.peers.empty()) {
    auto& peers = qos.wire_protocol().builtin.initialPeersList;
    peers.clear();
    for (const auto& p : config.peers) peers.push_back(udp_locator(p));
  }
}

/// Shared by the filter (transport threads) and the bus: a deterministic drop decision per message.
struct LossInjector {
  /// Entity id (4 bytes, big endian as on the wire) of this participant's liveliness-beat writer: spared.
  std::atomic<std::uint32_t> alive_writer{0};
  std::uint64_t state;
  std::uint32_t threshold;  // drop when (next() >> 32) < threshold
  std::atomic<std::uint64_t> drops{0}, passes{0};
  std::atomic<bool> enabled{false};
  std::mutex m;
  LossInjector(std::uint64_t seed, double percent)
      : state(seed * 0x9E3779B97F4A7C15ull + 1),
        threshold(static_cast<std::uint32_t>(percent / 100.0 * 4294967295.0)) {}
  bool drop() {
    if (!enabled.load()) return false;
    std::uint64_t z;
    {
      std::lock_guard<std::mutex> lock(m);
      z = (state += 0x9E3779B97F4A7C15ull);  // splitmix64
    }
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    const bool d = (z >> 32) < threshold;
    (d ? drops : passes)++;
    return d;
  }
};

/// True if an RTPS message carries participant announcements (SPDP, writer entity 0x000100c2) or this
/// participant's liveliness beats (writer entity `alive_writer`). Those are spared by the loss injection: the
/// experiment is about a degraded link inside a team that exists, and liveliness would otherwise be lost at
/// random and split the team's view of who is alive.
bool carries_liveliness(const rtps::CDRMessage_t& m, std::uint32_t alive_writer) {
  if (m.length < 20) return false;
  std::uint32_t pos = 20;  // RTPS header
  while (pos + 4 <= m.length) {
    const std::uint8_t id = m.buffer[pos];
    const std::uint8_t flags = m.buffer[pos + 1];
    const bool little = flags & 0x1;
    const std::uint16_t len = little ? std::uint16_t(m.buffer[pos + 2] | (m.buffer[pos + 3] << 8))
                                     : std::uint16_t((m.buffer[pos + 2] << 8) | m.buffer[pos + 3]);
    if (id == 0x15 && pos + 4 + 12 <= m.length) {  // DATA: extraFlags(2) octetsToInlineQos(2) readerId writerId
      const std::uint8_t* w = m.buffer + pos + 4 + 8;
      const std::uint32_t writer = (std::uint32_t(w[0]) << 24) | (std::uint32_t(w[1]) << 16) |
                                   (std::uint32_t(w[2]) << 8) | std::uint32_t(w[3]);
      if (writer == 0x000100c2u || (alive_writer != 0 && writer == alive_writer)) return true;
    }
    if (len == 0) break;  // last submessage extends to the end
    pos += 4 + len;
  }
  return false;
}

// Replaces every UDPv4 transport by Fast DDS' test transport, which drops what `loss` says (if any) and
// shows every outgoing message to `tap` (if any).
void install_test_transport(const std::shared_ptr<LossInjector>& loss,
                            const std::function<void(const unsigned char*, std::size_t)>& tap,
                            dds::DomainParticipantQos& qos, int domain) {
  // The test transport probes a peer given without a port on 4 participant ports only, whatever the
  // profile says: list the metatraffic ports of participant ids 0..119 explicitly (RTPS port mapping
  // 7400 + 250 domain + 10 + 2 id).
  auto& peers = qos.wire_protocol().builtin.initialPeersList;
  rtps::LocatorList_t expanded;
  for (const auto& p : peers) {
    if (p.port != 0) {
      expanded.push_back(p);
      continue;
    }
    for (std::uint32_t id = 0; id < 120; ++id) {
      rtps::Locator_t l = p;
      l.port = 7400 + 250 * static_cast<std::uint32_t>(domain) + 10 + 2 * id;
      expanded.push_back(l);
    }
  }
  peers = expanded;
  for (auto& t : qos.transport().user_transports) {
    auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t);
    if (!udp) continue;
    auto test = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
    test->interfaceWhiteList = udp->interfaceWhiteList;
    test->maxInitialPeersRange = udp->maxInitialPeersRange;
    test->sendBufferSize = udp->sendBufferSize;
    test->receiveBufferSize = udp->receiveBufferSize;
    test->TTL = udp->TTL;
    test->messages_filter_ = [loss, tap](rtps::CDRMessage_t& m) {
      if (tap) tap(m.buffer, m.length);
      return loss && !carries_liveliness(m, loss->alive_writer.load()) && loss->drop();
    };
    t = test;
  }
}

// DDS Security: the builtin plugins and this participant's files (see DdsConfig::security_dir).
void apply_security(const DdsConfig& config, dds::DomainParticipantQos& qos) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::absolute(config.security_dir);
  const std::string identity = config.security_identity.empty() ? config.participant_name : config.security_identity;
  const fs::path ca = dir / "ca" / "cert.pem", governance = dir / "governance.p7s";
  const fs::path cert = dir / identity / "cert.pem", key = dir / identity / "key.pem",
                 permissions = dir / identity / "permissions.p7s";
  for (const auto& f : {ca, governance, cert, key, permissions}) {
    if (!fs::exists(f)) {
      throw std::runtime_error("DDS Security: " + f.string() + " not found (identity '" + identity +
                               "'; make the material with deploy/make_security.sh " + dir.string() + ")");
    }
  }
  auto& props = qos.properties().properties();
  const auto file = [](const fs::path& p) { return "file://" + p.string(); };
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(ca));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(cert));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(key));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(ca));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(governance));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(permissions));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

struct DdsBus::Impl : public dds::DomainParticipantListener {
  /// One listener per reader: knows its topic, so no lookup is shared with the DDS threads.
  struct ReaderListener : public dds::DataReaderListener {
    ReaderListener(Impl* o, const TopicInfo* i) : owner(o), info(i) {}
    void on_data_available(dds::DataReader* reader) override { owner->take_all(reader, *info); }
    Impl* owner;
    const TopicInfo* info;
  };
  struct Received {
    const TopicInfo* topic;
    void* sample;
  };
  struct TopicEndpoints {
    const TopicInfo* info = nullptr;
    dds::Topic* topic = nullptr;
    dds::DataWriter* writer = nullptr;
    dds::DataReader* reader = nullptr;
    std::vector<RawCallback> callbacks;
    std::unique_ptr<ReaderListener> listener;
  };

  /// Receives the peers' liveliness beats (DDS threads): when each participant was last heard of.
  struct AliveListener : public dds::DataReaderListener {
    explicit AliveListener(Impl* o) : owner(o) {}
    void on_data_available(dds::DataReader* reader) override { owner->take_beats(reader); }
    Impl* owner;
  };

  DdsConfig config;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::map<std::string, TopicEndpoints, std::less<>> topics;

  mutable std::mutex mutex;  // guards queue, peers, stats.received
  std::condition_variable cv;
  std::deque<Received> queue;
  std::map<std::string, std::vector<std::string>> peers;  // guid -> announced locators
  std::map<std::string, std::string> names;               // guid -> participant name
  std::set<std::string> others;                           // guids of other teams' participants
  std::map<std::string, Clock::time_point> last_beat;     // guid -> when its last liveliness beat arrived
  std::set<std::string> seen;                             // names of every participant that ever beat
  BusStatistics stats;
  std::shared_ptr<LossInjector> loss;
  std::vector<rtps::octet> own_user_data;  // team_user_data(config.team)

  // The liveliness beat: this participant's writer, written by `beacon` every config.alive_period.
  dds::Topic* alive_topic = nullptr;
  dds::DataWriter* alive_writer = nullptr;
  dds::DataReader* alive_reader = nullptr;
  std::unique_ptr<AliveListener> alive_listener;
  std::thread beacon;
  std::mutex beacon_mutex;
  std::condition_variable beacon_cv;
  bool beacon_stop = false;
  std::string own_prefix;

  ~Impl() override {
    if (beacon.joinable()) {
      {
        std::lock_guard<std::mutex> lock(beacon_mutex);
        beacon_stop = true;
      }
      beacon_cv.notify_all();
      beacon.join();
    }
    if (participant) {
      participant->set_listener(nullptr);
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
    for (auto& r : queue) r.topic->delete_sample(r.sample);
  }

  // --- DDS callbacks (DDS threads) ---
  // Called on a DDS thread (or once on the caller's thread when the reader is created).
  void take_all(dds::DataReader* reader, const TopicInfo& info) {
    std::lock_guard<std::mutex> take_lock(take_mutex);
    dds::SampleInfo si;
    void* sample = info.make_sample();
    while (reader->take_next_sample(sample, &si) == ReturnCode_t::RETCODE_OK) {
      if (!si.valid_data) continue;  // dispose / unregister notifications carry no data
      {
        std::lock_guard<std::mutex> lock(mutex);
        queue.push_back({&info, sample});
      }
      cv.notify_one();
      sample = info.make_sample();
    }
    info.delete_sample(sample);
  }
  std::mutex take_mutex;

  void take_beats(dds::DataReader* reader) {
    msg::Alive beat;
    dds::SampleInfo si;
    const auto now = Clock::now();
    while (reader->take_next_sample(&beat, &si) == ReturnCode_t::RETCODE_OK) {
      if (!si.valid_data) continue;
      std::ostringstream guid;
      guid << si.sample_identity.writer_guid().guidPrefix;
      if (guid.str() == own_prefix) continue;  // our own beats
      std::lock_guard<std::mutex> lock(mutex);
      last_beat[guid.str()] = now;
      if (auto it = names.find(guid.str()); it != names.end()) seen.insert(it->second);
    }
  }

  // Writes a beat every alive_period until the bus is destroyed: from a thread of its own, so a process that
  // is busy (a slow step, a long computation, a start-up barrier) is not taken for dead.
  void run_beacon() {
    msg::Alive beat;
    std::unique_lock<std::mutex> lock(beacon_mutex);
    while (!beacon_stop) {
      beat.count(beat.count() + 1);
      alive_writer->write(&beat);
      beacon_cv.wait_for(lock, config.alive_period, [&] { return beacon_stop; });
    }
  }

  void start_liveliness(dds::DataWriterQos wq, dds::DataReaderQos rq);

  void on_participant_discovery(dds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    std::ostringstream guid;
    guid << info.info.m_guid.guidPrefix;
    std::lock_guard<std::mutex> lock(mutex);
    spdlog::debug("participant {} status {}", guid.str(), int(info.status));
    if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
      // Another team on this domain (or a participant of none): discovered, but never one of ours.
      const auto& ud = info.info.m_userData.data_vec();
      if (std::vector<rtps::octet>(ud.begin(), ud.end()) != own_user_data) {
        others.insert(guid.str());
        spdlog::debug("participant {} ({}) is not in team '{}': ignored", guid.str(),
                      info.info.m_participantName.to_string(), config.team);
        return;
      }
      std::vector<std::string> locs;
      auto add = [&](const auto& list, const char* what) {
        for (const auto& l : list) locs.push_back(std::string(what) + " " + locator_string(l));
      };
      add(info.info.metatraffic_locators.unicast, "metatraffic-unicast");
      add(info.info.metatraffic_locators.multicast, "metatraffic-multicast");
      add(info.info.default_locators.unicast, "user-unicast");
      add(info.info.default_locators.multicast, "user-multicast");
      peers[guid.str()] = std::move(locs);
      names[guid.str()] = info.info.m_participantName.to_string();
      if (last_beat.count(guid.str())) seen.insert(names[guid.str()]);  // a beat came first
    } else if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT ||
               info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
      // REMOVED: the peer deleted its participant (a clean exit): not alive from now on. DROPPED (lease
      // expired) does not happen within a run (the lease is longer than any run: docs/conventions.md, "Fast DDS:
      // the participant lease outlasts every run").
      peers.erase(guid.str());
      others.erase(guid.str());
      last_beat.erase(guid.str());
    }
  }

  TopicEndpoints& endpoints(const TopicInfo& info) {
    auto it = topics.find(info.name);
    if (it != topics.end()) return it->second;
    TopicEndpoints t;
    t.info = &info;
    dds::TopicDataType* support = make_type_support(info.type_name);
    if (!support) throw std::runtime_error("no DDS type support for " + std::string(info.type_name));
    dds::TypeSupport type(support);
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register type " + std::string(info.type_name));
    }
    t.topic = participant->create_topic(std::string(info.name), type.get_type_name(),
                                        dds::TOPIC_QOS_DEFAULT);
    if (!t.topic) throw std::runtime_error("cannot create topic " + std::string(info.name));
    return topics.emplace(std::string(info.name), std::move(t)).first->second;
  }
};

DdsBus::DdsBus(const DdsConfig& config) : impl_(std::make_unique<Impl>()) {
  check_team_name(config.team);
  impl_->config = config;
  impl_->own_user_data = team_user_data(config.team);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  const std::string where = "QoS profiles '" + config.profiles_file + "', profile '" + config.profile + "'";
  if (!std::filesystem::exists(config.profiles_file)) {
    throw std::runtime_error(where + ": file not found");
  }
  // Do not let Fast DDS look for a default profiles file of its own.
  factory->load_profiles();
  if (factory->load_XML_profiles_file(config.profiles_file) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(where + ": the XML file does not parse");
  }
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(config.profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(where + ": no such participant profile");
  }
  // Safety: the built-in transports multicast out of every interface (docs/conventions.md, "Fast DDS: never the
  // built-in transports"). Refuse them.
  if (qos.transport().use_builtin_transports) {
    throw std::runtime_error(where + ": uses the built-in transports; set <useBuiltinTransports>false");
  }
  if (qos.transport().user_transports.empty()) {
    throw std::runtime_error(where + ": declares no transport");
  }
  if (config.extra_transport) {
    qos.transport().user_transports.push_back(
        std::static_pointer_cast<eprosima::fastdds::rtps::TransportDescriptorInterface>(config.extra_transport));
  }
  if (!config.interface_address.empty() || !config.peers.empty()) {
    apply_address_overrides(config, qos);
  }
  if (config.loss_percent > 0) impl_->loss = std::make_shared<LossInjector>(config.loss_seed, config.loss_percent);
  if (impl_->loss || config.wire_tap) install_test_transport(impl_->loss, config.wire_tap, qos, config.domain_id);
  if (config.participant_id >= 0) qos.wire_protocol().participant_id = config.participant_id;
  qos.name(config.participant_name);
  qos.user_data().data_vec(impl_->own_user_data);
  if (!config.security_dir.empty()) apply_security(config, qos);
  impl_->participant = factory->create_participant(
      config.domain_id, qos, impl_.get(), dds::StatusMask::none());
  if (!impl_->participant) {
    throw std::runtime_error(where + ": cannot create the participant" +
                             (config.security_dir.empty() ? std::string()
                                                          : " (DDS Security material in " + config.security_dir +
                                                                " rejected: see the Fast DDS log)"));
  }
  // The team's partition: a writer and a reader match only if their publisher and subscriber share it.
  dds::PublisherQos pub_qos = dds::PUBLISHER_QOS_DEFAULT;
  dds::SubscriberQos sub_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  if (!config.team.empty()) {
    pub_qos.partition().push_back(config.team.c_str());
    sub_qos.partition().push_back(config.team.c_str());
  }
  impl_->publisher = impl_->participant->create_publisher(pub_qos);
  impl_->subscriber = impl_->participant->create_subscriber(sub_qos);
  if (!impl_->publisher || !impl_->subscriber) {
    throw std::runtime_error(where + ": cannot create publisher/subscriber");
  }
  // Check the writer and reader profiles now, so a wrong file fails at start, not at first use.
  dds::DataWriterQos wq;
  dds::DataReaderQos rq;
  if (impl_->publisher->get_datawriter_qos_from_profile(config.profile + "_writer", wq) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(where + ": no data_writer profile '" + config.profile + "_writer'");
  }
  if (impl_->subscriber->get_datareader_qos_from_profile(config.profile + "_reader", rq) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(where + ": no data_reader profile '" + config.profile + "_reader'");
  }
  reliable_ = wq.reliability().kind == dds::RELIABLE_RELIABILITY_QOS;
  history_depth_ = wq.history().kind == dds::KEEP_LAST_HISTORY_QOS ? wq.history().depth : 0;
  impl_->start_liveliness(wq, rq);
}

// The liveliness beat's endpoints: the profile's writer and reader QoS (transports, liveliness) made best
// effort, volatile, keep last 1, no data sharing (only the newest beat matters, and a dead writer's shared
// memory is never read). Under DDS Security a participant not permitted to publish coopnav/Alive (the
// rogue tool) goes without: nobody watches it.
void DdsBus::Impl::start_liveliness(dds::DataWriterQos wq, dds::DataReaderQos rq) {
  auto& d = *this;
  {
    std::ostringstream own;
    own << d.participant->guid().guidPrefix;
    d.own_prefix = own.str();
  }
  dds::TypeSupport type(new msg::AlivePubSubType());
  if (type.register_type(d.participant) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot register type " + type.get_type_name());
  }
  d.alive_topic = d.participant->create_topic(kAliveTopic, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  if (!d.alive_topic) throw std::runtime_error(std::string("cannot create topic ") + kAliveTopic);
  const auto newest_only = [](auto& q) {  // the same on both ends, or they do not match
    q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 1;
    q.resource_limits() = dds::ResourceLimitsQosPolicy();
    q.data_sharing().off();
  };
  newest_only(wq);
  newest_only(rq);
  d.alive_listener = std::make_unique<Impl::AliveListener>(&d);
  d.alive_reader = d.subscriber->create_datareader(d.alive_topic, rq, d.alive_listener.get(),
                                                   dds::StatusMask::data_available());
  d.alive_writer = d.publisher->create_datawriter(d.alive_topic, wq);
  if (!d.alive_writer || !d.alive_reader) {
    if (d.config.security_dir.empty()) throw std::runtime_error(std::string("cannot create the endpoints of ") + kAliveTopic);
    spdlog::warn("{}: not permitted to use {}: its peers cannot watch its liveliness", d.config.participant_name,
                 kAliveTopic);
    return;
  }
  if (d.loss) {
    const auto& e = d.alive_writer->guid().entityId.value;
    d.loss->alive_writer = (std::uint32_t(e[0]) << 24) | (std::uint32_t(e[1]) << 16) | (std::uint32_t(e[2]) << 8) |
                           std::uint32_t(e[3]);
  }
  d.beacon = std::thread([&d] { d.run_beacon(); });
}

DdsBus::~DdsBus() = default;

namespace {

// The VIO lockstep topics carry a robot's whole state or a reply's covariance (60-200 kB a sample) once or a few
// times per image, and no step waits on more than the last few of them (a repair sends again what is missing): a
// writer keeps the last kVioHistory of its samples instead of the profile's depth (4000: a 3-robot CEC-VIO run over
// the whole of udel_gore grew to 1.2 GB at the centre and 0.5 GB per agent, docs/cec_vio.md).
constexpr int kVioHistory = 64;
bool vio_state_topic(std::string_view topic) {
  for (const char* t : {"coopnav/FeatureFrame", "coopnav/FeatureRequest", "coopnav/CloneWindow", "coopnav/CecVioState",
                        "coopnav/CecVioCorrection", "coopnav/NeighbourReply"}) {
    if (topic == t) return true;
  }
  return false;
}

}  // namespace

void DdsBus::prepare_raw(const TopicInfo& info) {
  auto& t = impl_->endpoints(info);
  if (!t.writer && vio_state_topic(info.name)) {
    dds::DataWriterQos wq;
    impl_->publisher->get_datawriter_qos_from_profile(impl_->config.profile + "_writer", wq);  // checked at start
    if (wq.history().kind == dds::KEEP_LAST_HISTORY_QOS && wq.history().depth > kVioHistory) {
      wq.history().depth = kVioHistory;
      wq.resource_limits().max_samples_per_instance = kVioHistory;
      wq.resource_limits().allocated_samples = std::min(wq.resource_limits().allocated_samples, kVioHistory);
    }
    t.writer = impl_->publisher->create_datawriter(t.topic, wq);
  }
  if (!t.writer) {
    t.writer = impl_->publisher->create_datawriter_with_profile(t.topic, impl_->config.profile + "_writer");
    if (!t.writer) {
      throw std::runtime_error("cannot create writer for " + std::string(info.name) +
                               (impl_->config.security_dir.empty() ? "" : " (not permitted by its DDS Security permissions?)"));
    }
  }
}

DdsBus::MatchCounts DdsBus::matched(std::string_view topic) const {
  MatchCounts m;
  auto it = impl_->topics.find(topic);
  if (it == impl_->topics.end()) return m;
  if (it->second.writer) {
    dds::PublicationMatchedStatus s;
    it->second.writer->get_publication_matched_status(s);
    m.writer_matched = s.current_count;
  }
  if (it->second.reader) {
    dds::SubscriptionMatchedStatus s;
    it->second.reader->get_subscription_matched_status(s);
    m.reader_matched = s.current_count;
  }
  return m;
}

void DdsBus::publish_raw(const TopicInfo& info, const void* sample) {
  prepare_raw(info);
  auto& t = impl_->endpoints(info);
  const std::size_t bytes = info.size_of(sample);
  if (!t.writer->write(const_cast<void*>(sample))) {
    throw std::runtime_error("write failed on " + std::string(info.name));
  }
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto& c = impl_->stats.sent[std::string(info.name)];
  c.messages += 1;
  c.bytes += bytes;
}

void DdsBus::subscribe_raw(const TopicInfo& info, RawCallback callback) {
  auto& t = impl_->endpoints(info);
  t.callbacks.push_back(std::move(callback));
  if (!t.reader) {
    t.listener = std::make_unique<Impl::ReaderListener>(impl_.get(), &info);
    t.reader = impl_->subscriber->create_datareader_with_profile(
        t.topic, impl_->config.profile + "_reader", t.listener.get(), dds::StatusMask::data_available());
    if (!t.reader) {
      throw std::runtime_error("cannot create reader for " + std::string(info.name) +
                               (impl_->config.security_dir.empty() ? "" : " (not permitted by its DDS Security permissions?)"));
    }
  }
}

std::size_t DdsBus::poll(std::chrono::milliseconds timeout) {
  std::deque<Impl::Received> batch;
  {
    std::unique_lock<std::mutex> lock(impl_->mutex);
    if (impl_->queue.empty() && timeout.count() > 0) {
      impl_->cv.wait_for(lock, timeout, [&] { return !impl_->queue.empty(); });
    }
    batch.swap(impl_->queue);
    for (const auto& r : batch) {
      auto& c = impl_->stats.received[std::string(r.topic->name)];
      c.messages += 1;
      c.bytes += r.topic->size_of(r.sample);
    }
  }
  for (auto& r : batch) {
    auto it = impl_->topics.find(r.topic->name);
    if (it != impl_->topics.end()) {
      for (std::size_t i = 0; i < it->second.callbacks.size(); ++i) it->second.callbacks[i](r.sample);
    }
    r.topic->delete_sample(r.sample);
    r.sample = nullptr;
  }
  return batch.size();
}

std::size_t DdsBus::peer_count() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->peers.size();
}

const BusStatistics& DdsBus::statistics() const { return impl_->stats; }

void DdsBus::enable_injected_loss(bool on) {
  if (impl_->loss) impl_->loss->enabled = on;
}

std::uint64_t DdsBus::injected_drops() const { return impl_->loss ? impl_->loss->drops.load() : 0; }
std::uint64_t DdsBus::injected_passes() const { return impl_->loss ? impl_->loss->passes.load() : 0; }

std::map<std::string, bool> DdsBus::participants_by_name() const {
  const auto now = Clock::now();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::map<std::string, bool> out;
  for (const auto& name : impl_->seen) out[name] = false;
  // A restarted process is a new participant with the same name: the name is alive while any participant
  // of that name beats.
  for (const auto& [guid, t] : impl_->last_beat) {
    const auto it = impl_->names.find(guid);
    if (it != impl_->names.end() && now - t <= impl_->config.alive_timeout) out[it->second] = true;
  }
  return out;
}

std::size_t DdsBus::other_team_participants() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->others.size();
}

std::map<std::string, std::vector<std::string>> DdsBus::discovered_locators() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->peers;
}

}  // namespace coopnav::transport
