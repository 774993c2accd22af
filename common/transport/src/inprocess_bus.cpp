#include "coopnav/transport/inprocess_bus.hpp"

#include <algorithm>

namespace coopnav::transport {

TrafficCounter BusStatistics::total_sent() const {
  TrafficCounter t;
  for (const auto& [_, c] : sent) {
    t.messages += c.messages;
    t.bytes += c.bytes;
  }
  return t;
}

TrafficCounter BusStatistics::total_received() const {
  TrafficCounter t;
  for (const auto& [_, c] : received) {
    t.messages += c.messages;
    t.bytes += c.bytes;
  }
  return t;
}

std::unique_ptr<InProcessBus> InProcessNetwork::join(int label) {
  auto bus = std::make_unique<InProcessBus>(*this, label);
  endpoints_.push_back(bus.get());
  return bus;
}

void InProcessNetwork::leave(InProcessBus* endpoint) {
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), endpoint), endpoints_.end());
  held_.erase(std::remove_if(held_.begin(), held_.end(), [&](const Held& h) { return h.to == endpoint; }), held_.end());
}

std::size_t InProcessNetwork::run_until_idle() {
  std::size_t delivered = 0;
  bool any = true;
  while (any) {
    any = false;
    // Index loop: callbacks may join or leave endpoints.
    for (std::size_t i = 0; i < endpoints_.size(); ++i) {
      const std::size_t n = endpoints_[i]->poll();
      delivered += n;
      any = any || n > 0;
    }
  }
  return delivered;
}

void InProcessNetwork::deliver(InProcessBus* from, const TopicInfo& topic, const void* sample) {
  if (send_hook_) send_hook_(from->label_, topic, sample);
  const std::size_t bytes = topic.size_of(sample);
  auto& sent = from->stats_.sent[std::string(topic.name)];
  sent.messages += 1;
  sent.bytes += bytes;
  std::shared_ptr<const void> copy;  // one copy shared by all receivers (they get const refs)
  for (InProcessBus* to : endpoints_) {
    if (!to->subscribed(topic.name)) continue;
    if (drop_ && to != from && drop_(from->label_, to->label_, topic.name)) {
      ++dropped_;
      continue;
    }
    if (!copy) copy = topic.copy(sample);
    if (hold_ && to != from && hold_(from->label_, to->label_, topic.name)) {
      held_.push_back({from->label_, to, &topic, copy, bytes});
      continue;
    }
    to->inbox_.push_back({&topic, copy, bytes});
  }
}

std::size_t InProcessNetwork::release_held(const DropFilter& which) {
  std::size_t released = 0;
  for (auto it = held_.begin(); it != held_.end();) {
    if (which && !which(it->from_label, it->to->label_, it->topic->name)) {
      ++it;
      continue;
    }
    it->to->inbox_.push_back({it->topic, it->sample, it->bytes});
    ++released;
    it = held_.erase(it);
  }
  return released;
}

InProcessBus::~InProcessBus() { network_.leave(this); }

bool InProcessBus::subscribed(std::string_view topic) const {
  return callbacks_.find(topic) != callbacks_.end();
}

void InProcessBus::publish_raw(const TopicInfo& topic, const void* sample) {
  network_.deliver(this, topic, sample);
}

void InProcessBus::subscribe_raw(const TopicInfo& topic, RawCallback callback) {
  callbacks_[std::string(topic.name)].push_back(std::move(callback));
}

std::size_t InProcessBus::poll(std::chrono::milliseconds /*timeout: never blocks*/) {
  std::size_t n = 0;
  // Runs of one topic are the rule (a team's Heartbeats): look the counter and callbacks up once per
  // run, not per sample (the counter lookup built a std::string each time). Map nodes never move.
  const TopicInfo* topic = nullptr;
  TrafficCounter* rec = nullptr;
  decltype(callbacks_)::iterator it;
  while (!inbox_.empty()) {
    Pending p = std::move(inbox_.front());
    inbox_.pop_front();
    if (p.topic != topic) {
      topic = p.topic;
      rec = &stats_.received[std::string(topic->name)];
      it = callbacks_.find(topic->name);
    } else if (it == callbacks_.end()) {
      it = callbacks_.find(topic->name);  // a callback may have subscribed to it meanwhile
    }
    rec->messages += 1;
    rec->bytes += p.bytes;
    if (it != callbacks_.end()) {
      // Index loop: a callback may subscribe more callbacks to this topic.
      for (std::size_t i = 0; i < it->second.size(); ++i) it->second[i](p.sample.get());
    }
    ++n;
  }
  return n;
}

std::size_t InProcessBus::peer_count() const { return network_.endpoint_count() - 1; }

}  // namespace coopnav::transport
