// Deterministic in-process Bus for unit tests and Monte Carlo runs: no threads, no sockets.
// An InProcessNetwork joins any number of InProcessBus endpoints. publish() copies the sample once
// and appends it, in publication order, to the inbox of every endpoint subscribed to the topic;
// poll() on an endpoint dispatches its inbox in FIFO order. Delivery order therefore depends only
// on the order of calls, never on timing.
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coopnav/transport/bus.hpp"

namespace coopnav::transport {

class InProcessBus;

class InProcessNetwork {
public:
  /// A new endpoint on this network. The network must outlive it.
  std::unique_ptr<InProcessBus> join();
  /// Polls every endpoint, repeatedly, until no inbox holds a sample. Returns samples delivered.
  std::size_t run_until_idle();
  std::size_t endpoint_count() const { return endpoints_.size(); }

private:
  friend class InProcessBus;
  void leave(InProcessBus* endpoint);
  void deliver(InProcessBus* from, const TopicInfo& topic, const void* sample);
  std::vector<InProcessBus*> endpoints_;
};

class InProcessBus final : public Bus {
public:
  explicit InProcessBus(InProcessNetwork& network) : network_(network) {}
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
  std::map<std::string, std::vector<RawCallback>, std::less<>> callbacks_;
  std::deque<Pending> inbox_;
  BusStatistics stats_;
};

}  // namespace coopnav::transport
