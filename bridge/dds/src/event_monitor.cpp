#include "dexphase/bridge/dds/event_monitor.hpp"

#include <atomic>

#include "participant.hpp"

namespace dexphase::bridge::dds {

struct DdsEventMonitor::Impl {
  explicit Impl(const DdsOptions& o) : part(o) {}
  ~Impl() { part.close(); }  // waits for running listeners

  detail::Participant part;
  detail::Inbox<Item> items;
  std::atomic<std::uint64_t> bad{0};
};

namespace {

void on_event(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* s = static_cast<DdsEventMonitor::Impl*>(arg);
  dexphase_msg_Event m{};
  void* buf[1] = {&m};
  dds_sample_info_t info;
  while (dds_take(rd, buf, &info, 1, 1) > 0) {
    if (!info.valid_data) continue;
    DdsEventMonitor::Item item;
    item.kind = DdsEventMonitor::Item::Kind::kEvent;
    item.event = decode_event(m);
    if (!item.event.kind_known) {
      s->bad.fetch_add(1);
      continue;
    }
    s->items.push(std::move(item));
  }
}

void on_session(dds_entity_t rd, void* arg) {
  DEXPHASE_LISTENER_SCOPE();
  auto* s = static_cast<DdsEventMonitor::Impl*>(arg);
  dexphase_msg_Session m{};
  void* buf[1] = {&m};
  dds_sample_info_t info;
  while (dds_take(rd, buf, &info, 1, 1) > 0) {
    if (!info.valid_data) continue;
    DdsEventMonitor::Item item;
    item.kind = DdsEventMonitor::Item::Kind::kSession;
    item.session = decode_session(m);
    s->items.push(std::move(item));
  }
}

}  // namespace

DdsEventMonitor::DdsEventMonitor(const DdsOptions& options) : impl_(std::make_unique<Impl>(options)) {
  Impl& s = *impl_;
  const detail::Participant& p = s.part;
  dds_listener_t* l = dds_create_listener(&s);
  dds_lset_data_available(l, on_event);
  p.reader(p.topics().events, p.events_qos(false), l);
  dds_delete_listener(l);
  l = dds_create_listener(&s);
  dds_lset_data_available(l, on_session);
  p.reader(p.topics().session, p.session_qos(), l);
  dds_delete_listener(l);
}

DdsEventMonitor::~DdsEventMonitor() = default;

std::optional<DdsEventMonitor::Item> DdsEventMonitor::next(std::chrono::nanoseconds timeout) {
  return impl_->items.wait(timeout, [](const Item&) { return true; });
}

std::uint64_t DdsEventMonitor::bad_samples() const { return impl_->bad.load(); }

}  // namespace dexphase::bridge::dds
