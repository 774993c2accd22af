// Deterministic in-process Bus for unit tests and Monte Carlo runs: no threads, no sockets.
// An InProcessNetwork joins any number of InProcessBus endpoints. publish() copies the sample once
// and appends it, in publication order, to the inbox of every endpoint subscribed to the topic;
// poll() on an endpoint dispatches its inbox in FIFO order. Delivery order therefore depends only
// on the order of calls, never on timing.
#pragma once

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/transport/bus.hpp"

namespace coopnav::transport {

class InProcessBus;

class InProcessNetwork {
public:
  /// A new endpoint on this network, named `label` for the drop filter (e.g. a robot id). The network must
  /// outlive it.
  std::unique_ptr<InProcessBus> join(int label = -1);
  /// Fault injection for tests: called once per sample and receiving endpoint other than the sender (an
  /// endpoint always hears itself, as a DDS participant does); true drops that delivery. Deterministic as
  /// long as the filter is (e.g. a seeded generator): delivery order depends only on the order of calls.
  using DropFilter = std::function<bool(int from_label, int to_label, std::string_view topic)>;
  void set_drop_filter(DropFilter filter) { drop_ = std::move(filter); }
  std::size_t dropped() const { return dropped_; }
  /// Delay instead of loss (a partition under reliable QoS): a delivery for which `hold` is true is kept
  /// aside, in order, until release_held() lets it through. The same signature as the drop filter.
  void set_hold_filter(DropFilter hold) { hold_ = std::move(hold); }
  /// Delivers the held samples for which `which` is true (all when empty), in the order they were sent;
  /// the others stay held. Returns how many it released.
  std::size_t release_held(const DropFilter& which = {});
  std::size_t held() const { return held_.size(); }
  /// Called once per published sample, before it is delivered (tests: which sample a sender is at).
  using SendHook = std::function<void(int from_label, const TopicInfo& topic, const void* sample)>;
  void set_send_hook(SendHook hook) { send_hook_ = std::move(hook); }
  /// Polls every endpoint, repeatedly, until no inbox holds a sample. Returns samples delivered.
  std::size_t run_until_idle();
  std::size_t endpoint_count() const { return endpoints_.size(); }

private:
  friend class InProcessBus;
  void leave(InProcessBus* endpoint);
  void deliver(InProcessBus* from, const TopicInfo& topic, const void* sample);
  std::vector<InProcessBus*> endpoints_;
  DropFilter drop_, hold_;
  SendHook send_hook_;
  std::size_t dropped_ = 0;
  struct Held {
    int from_label;
    InProcessBus* to;
    const TopicInfo* topic;
    std::shared_ptr<const void> sample;
    std::size_t bytes;
  };
  std::deque<Held> held_;
};

class InProcessBus final : public Bus {
public:
  explicit InProcessBus(InProcessNetwork& network, int label = -1) : network_(network), label_(label) {}
  int label() const { return label_; }
  ~InProcessBus() override;
  InProcessBus(const InProcessBus&) = delete;
  InProcessBus& operator=(const InProcessBus&) = delete;

  std::size_t poll(std::chrono::milliseconds timeout = std::chrono::milliseconds(0)) override;
  std::size_t peer_count() const override;
  const BusStatistics& statistics() const override { return stats_; }
  std::size_t pending() const { return inbox_.size(); }

protected:
  void publish_raw(const TopicInfo& topic, const void* sample) override;
  void subscribe_raw(const TopicInfo& topic, RawCallback callback) override;

private:
  friend class InProcessNetwork;
  struct Pending {
    const TopicInfo* topic;
    std::shared_ptr<const void> sample;
    std::size_t bytes;
  };
  bool subscribed(std::string_view topic) const;

  InProcessNetwork& network_;
  int label_;
  std::map<std::string, std::vector<RawCallback>, std::less<>> callbacks_;
  std::deque<Pending> inbox_;
  BusStatistics stats_;
};

}  // namespace coopnav::transport
