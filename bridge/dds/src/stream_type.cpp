#include "dexphase/bridge/dds/stream_type.hpp"

#include <atomic>
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wcast-align"
#include "dds/ddsi/ddsi_serdata.h"
#include "dds/ddsi/ddsi_sertype.h"
#include "dds/ddsi/q_radmin.h"
#pragma GCC diagnostic pop

static_assert(std::endian::native == std::endian::little, "the stream codec writes the C struct as XCDR1 little-endian");

namespace dexphase::bridge::dds {

namespace {

// --- the types' members in declaration order (offset in the C struct, element size, count)
struct Member {
  std::size_t offset, size, count;
};

#define DEXPHASE_MEMBER(T, m) Member{offsetof(T, m), sizeof(T{}.m[0]), sizeof(T{}.m) / sizeof(T{}.m[0])}
#define DEXPHASE_SCALAR(T, m) Member{offsetof(T, m), sizeof(T{}.m), 1}

using State = dexphase_msg_HandState;
using Command = dexphase_msg_HandCommand;

constexpr Member kStateMembers[] = {
    DEXPHASE_SCALAR(State, stamp_ns),   DEXPHASE_SCALAR(State, frame_seq),  DEXPHASE_SCALAR(State, command_seq),
    DEXPHASE_SCALAR(State, session_id), DEXPHASE_SCALAR(State, state),      DEXPHASE_SCALAR(State, dof),
    DEXPHASE_SCALAR(State, fingers),    DEXPHASE_SCALAR(State, skin_per_tick), DEXPHASE_MEMBER(State, q),
    DEXPHASE_MEMBER(State, qd),         DEXPHASE_MEMBER(State, tau),        DEXPHASE_MEMBER(State, tip_force),
    DEXPHASE_MEMBER(State, skin_accel), DEXPHASE_MEMBER(State, stress_rate),
};
constexpr Member kCommandMembers[] = {
    DEXPHASE_SCALAR(Command, stamp_ns), DEXPHASE_SCALAR(Command, sequence_number),
    DEXPHASE_SCALAR(Command, session_id), DEXPHASE_SCALAR(Command, dof),
    DEXPHASE_MEMBER(Command, tau_ff),   DEXPHASE_MEMBER(Command, q_des),
    DEXPHASE_MEMBER(Command, qd_des),   DEXPHASE_MEMBER(Command, kp),
    DEXPHASE_MEMBER(Command, kd),       DEXPHASE_SCALAR(Command, marks),
};
#undef DEXPHASE_MEMBER
#undef DEXPHASE_SCALAR

// XCDR1 aligns each primitive to its size: the offsets the member walk gives, which must
// be the C struct's offsets for the memcpy fast path to be the wire format.
template <std::size_t N>
constexpr bool xcdr1_is_c_layout(const Member (&ms)[N], std::size_t struct_size) {
  std::size_t pos = 0;
  for (const Member& m : ms) {
    pos = (pos + m.size - 1) / m.size * m.size;
    if (pos != m.offset) return false;
    pos += m.size * m.count;
  }
  return pos == struct_size;
}
static_assert(xcdr1_is_c_layout(kStateMembers, sizeof(State)), "HandState: C layout differs from XCDR1");
static_assert(xcdr1_is_c_layout(kCommandMembers, sizeof(Command)), "HandCommand: C layout differs from XCDR1");

struct TypeInfo {
  const char* type_name;
  std::size_t struct_size;
  const Member* members;
  std::size_t n_members;
};

const TypeInfo kState{dexphase_msg_HandState_desc.m_typename, sizeof(State), kStateMembers, std::size(kStateMembers)};
const TypeInfo kCommand{dexphase_msg_HandCommand_desc.m_typename, sizeof(Command), kCommandMembers,
                        std::size(kCommandMembers)};

const TypeInfo& info_of(StreamKind k) { return k == StreamKind::kState ? kState : kCommand; }

// encoding identifiers (DDSI-RTPS 10.5, XTypes 7.6.3.1.2)
constexpr std::uint16_t kCdrBe = 0x0000, kCdrLe = 0x0001, kCdr2Be = 0x0006, kCdr2Le = 0x0007;

std::size_t serialize(const TypeInfo& t, const void* sample, unsigned char* out) {
  out[0] = 0x00;
  out[1] = 0x01;  // CDR_LE
  out[2] = out[3] = 0x00;
  unsigned char* body = out + 4;
  std::memcpy(body, sample, t.struct_size);
  // zero the padding between members (the struct's padding bytes are unspecified)
  for (std::size_t i = 0; i + 1 < t.n_members; ++i) {
    const std::size_t end = t.members[i].offset + t.members[i].size * t.members[i].count;
    if (end < t.members[i + 1].offset) std::memset(body + end, 0, t.members[i + 1].offset - end);
  }
  return 4 + t.struct_size;
}

bool deserialize(const TypeInfo& t, const unsigned char* in, std::size_t size, void* sample) {
  if (size < 4) return false;
  const std::uint16_t id = static_cast<std::uint16_t>((in[0] << 8) | in[1]);
  const bool xcdr2 = id == kCdr2Be || id == kCdr2Le;
  const bool big = id == kCdrBe || id == kCdr2Be;
  if (id != kCdrBe && id != kCdrLe && id != kCdr2Be && id != kCdr2Le) return false;
  const unsigned char* body = in + 4;
  const std::size_t n = size - 4;
  auto* out = static_cast<unsigned char*>(sample);
  if (id == kCdrLe && n >= t.struct_size) {
    std::memcpy(out, body, t.struct_size);
    return true;
  }
  const std::size_t max_align = xcdr2 ? 4 : 8;
  std::size_t pos = 0;
  for (std::size_t i = 0; i < t.n_members; ++i) {
    const Member& m = t.members[i];
    const std::size_t a = m.size < max_align ? m.size : max_align;
    pos = (pos + a - 1) / a * a;
    if (pos + m.size * m.count > n) return false;
    for (std::size_t k = 0; k < m.count; ++k) {
      unsigned char* dst = out + m.offset + k * m.size;
      const unsigned char* src = body + pos + k * m.size;
      if (big)
        for (std::size_t b = 0; b < m.size; ++b) dst[b] = src[m.size - 1 - b];
      else
        std::memcpy(dst, src, m.size);
    }
    pos += m.size * m.count;
  }
  return true;
}

// --- the pool of serdata
// room for the XCDR1/XCDR2 payload of the larger type (XCDR2 is never longer) plus slack
constexpr std::size_t kMaxPayload = 4 + (sizeof(State) > sizeof(Command) ? sizeof(State) : sizeof(Command)) + 16;
constexpr std::size_t kPoolSlots = 256;

struct Serdata {
  ddsi_serdata c;  // first: Cyclone sees this
  std::uint32_t size = 0;
  bool pooled = false;
  std::uint32_t slot = 0;
  alignas(8) unsigned char data[kMaxPayload];
};

struct Sertype {
  ddsi_sertype c;  // first
  const TypeInfo* info = nullptr;
};

// Lock-free: a slot is taken by a compare-exchange on its flag; no ABA (indices, not a list).
class Pool {
 public:
  Serdata* take() {
    for (std::size_t k = 0; k < kPoolSlots; ++k) {
      const std::size_t i = hint_.fetch_add(1, std::memory_order_relaxed) % kPoolSlots;
      bool expected = false;
      if (!used_[i].load(std::memory_order_relaxed) &&
          used_[i].compare_exchange_strong(expected, true, std::memory_order_acquire)) {
        Serdata* d = &slots_[i];
        d->pooled = true;
        d->slot = static_cast<std::uint32_t>(i);
        return d;
      }
    }
    misses_.fetch_add(1, std::memory_order_relaxed);
    Serdata* d = new Serdata;  // exhausted: the heap (counted)
    d->pooled = false;
    return d;
  }
  void give(Serdata* d) {
    if (d->pooled)
      used_[d->slot].store(false, std::memory_order_release);
    else
      delete d;
  }
  std::uint64_t misses() const { return misses_.load(std::memory_order_relaxed); }

 private:
  Serdata slots_[kPoolSlots];
  std::atomic<bool> used_[kPoolSlots] = {};
  std::atomic<std::size_t> hint_{0};
  std::atomic<std::uint64_t> misses_{0};
};

Pool& pool() {
  static Pool* p = new Pool;  // process-wide, never freed (serdata may outlive any topic)
  return *p;
}

const Sertype& sertype_of(const ddsi_sertype* t) { return *reinterpret_cast<const Sertype*>(t); }
Serdata& serdata_of(ddsi_serdata* d) { return *reinterpret_cast<Serdata*>(d); }
const Serdata& serdata_of(const ddsi_serdata* d) { return *reinterpret_cast<const Serdata*>(d); }

Serdata* new_serdata(const ddsi_sertype* type, ddsi_serdata_kind kind) {
  Serdata* d = pool().take();
  std::memset(&d->c, 0, sizeof d->c);
  ddsi_serdata_init(&d->c, type, kind);
  d->c.hash = type->serdata_basehash;  // keyless: one instance
  d->size = 0;
  return d;
}

// --- serdata ops
bool sd_eqkey(const ddsi_serdata*, const ddsi_serdata*) { return true; }  // keyless
uint32_t sd_get_size(const ddsi_serdata* d) { return serdata_of(d).size; }

ddsi_serdata* sd_from_ser(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* frag, size_t size) {
  if (size > kMaxPayload) return nullptr;
  Serdata* d = new_serdata(type, kind);
  std::uint32_t off = 0;
  for (; frag; frag = frag->nextfrag) {
    const std::uint32_t end = frag->maxp1 < size ? frag->maxp1 : static_cast<std::uint32_t>(size);
    if (end > off && frag->min <= off) {
      const unsigned char* payload = NN_RMSG_PAYLOADOFF(frag->rmsg, NN_RDATA_PAYLOAD_OFF(frag));
      std::memcpy(d->data + off, payload + (off - frag->min), end - off);
      off = end;
    }
  }
  d->size = static_cast<std::uint32_t>(size);
  return &d->c;
}

ddsi_serdata* sd_from_ser_iov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                              const ddsrt_iovec_t* iov, size_t size) {
  if (size > kMaxPayload) return nullptr;
  Serdata* d = new_serdata(type, kind);
  std::size_t off = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && off < size; ++i) {
    const std::size_t n = iov[i].iov_len < size - off ? iov[i].iov_len : size - off;
    std::memcpy(d->data + off, iov[i].iov_base, n);
    off += n;
  }
  d->size = static_cast<std::uint32_t>(size);
  return &d->c;
}

ddsi_serdata* sd_from_keyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  Serdata* d = new_serdata(type, SDK_KEY);
  d->data[0] = 0x00;
  d->data[1] = 0x01;
  d->data[2] = d->data[3] = 0x00;
  d->size = 4;
  return &d->c;
}

ddsi_serdata* sd_from_sample(const ddsi_sertype* type, ddsi_serdata_kind kind, const void* sample) {
  Serdata* d = new_serdata(type, kind);
  if (kind == SDK_DATA) {
    d->size = static_cast<std::uint32_t>(serialize(*sertype_of(type).info, sample, d->data));
  } else {
    d->data[0] = 0x00;
    d->data[1] = 0x01;
    d->data[2] = d->data[3] = 0x00;
    d->size = 4;
  }
  return &d->c;
}

void sd_to_ser(const ddsi_serdata* d, size_t off, size_t sz, void* buf) {
  std::memcpy(buf, serdata_of(d).data + off, sz);
}

ddsi_serdata* sd_to_ser_ref(const ddsi_serdata* d, size_t off, size_t sz, ddsrt_iovec_t* ref) {
  ref->iov_base = const_cast<unsigned char*>(serdata_of(d).data + off);
  ref->iov_len = static_cast<ddsrt_iov_len_t>(sz);
  return ddsi_serdata_ref(d);
}

void sd_to_ser_unref(ddsi_serdata* d, const ddsrt_iovec_t*) { ddsi_serdata_unref(d); }

bool sd_to_sample(const ddsi_serdata* d, void* sample, void**, void*) {
  const Serdata& s = serdata_of(d);
  if (d->kind != SDK_DATA) return true;  // keyless: a key-only sample has no fields
  return deserialize(*sertype_of(d->type).info, s.data, s.size, sample);
}

ddsi_serdata* sd_to_untyped(const ddsi_serdata* d) {
  Serdata* u = new_serdata(d->type, SDK_KEY);
  u->data[0] = 0x00;
  u->data[1] = 0x01;
  u->data[2] = u->data[3] = 0x00;
  u->size = 4;
  return &u->c;
}

bool sd_untyped_to_sample(const ddsi_sertype*, const ddsi_serdata*, void*, void**, void*) { return true; }

void sd_free(ddsi_serdata* d) { pool().give(&serdata_of(d)); }

size_t sd_print(const ddsi_sertype* type, const ddsi_serdata* d, char* buf, size_t size) {
  return static_cast<size_t>(std::snprintf(buf, size, "%s (%u bytes)", sertype_of(type).info->type_name,
                                           serdata_of(d).size));
}

void sd_get_keyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) { std::memset(buf->value, 0, sizeof buf->value); }

const ddsi_serdata_ops kSerdataOps = {
    sd_eqkey,    sd_get_size,  sd_from_ser,    sd_from_ser_iov,      sd_from_keyhash, sd_from_sample,
    sd_to_ser,   sd_to_ser_ref, sd_to_ser_unref, sd_to_sample,       sd_to_untyped,   sd_untyped_to_sample,
    sd_free,     sd_print,     sd_get_keyhash,
#ifdef DDS_HAS_SHM
    nullptr,     nullptr,
#endif
};

// --- sertype ops
void st_free(ddsi_sertype* t) {
  ddsi_sertype_fini(t);
  delete reinterpret_cast<Sertype*>(t);
}

void st_zero_samples(const ddsi_sertype* t, void* samples, size_t count) {
  std::memset(samples, 0, sertype_of(t).info->struct_size * count);
}

void st_realloc_samples(void** ptrs, const ddsi_sertype* t, void* old, size_t oldcount, size_t count) {
  const std::size_t sz = sertype_of(t).info->struct_size;
  auto* p = static_cast<unsigned char*>(oldcount == count ? old : std::realloc(old, sz * count));
  if (p && count > oldcount) std::memset(p + sz * oldcount, 0, sz * (count - oldcount));
  for (size_t i = 0; i < count; ++i) ptrs[i] = p ? p + sz * i : nullptr;
}

void st_free_samples(const ddsi_sertype*, void** ptrs, size_t, dds_free_op_t op) {
  // fixed-size samples own nothing; free the array when asked
  if ((op & DDS_FREE_ALL_BIT) && ptrs) std::free(ptrs[0]);
}

bool st_equal(const ddsi_sertype* a, const ddsi_sertype* b) { return sertype_of(a).info == sertype_of(b).info; }
uint32_t st_hash(const ddsi_sertype* t) {
  return sertype_of(t).info == &kState ? 0x5354u : 0x434du;
}

size_t st_serialized_size(const ddsi_sertype* t, const void*) { return 4 + sertype_of(t).info->struct_size; }
bool st_serialize_into(const ddsi_sertype* t, const void* sample, void* dst, size_t dst_size) {
  if (dst_size < 4 + sertype_of(t).info->struct_size) return false;
  serialize(*sertype_of(t).info, sample, static_cast<unsigned char*>(dst));
  return true;
}

const ddsi_sertype_ops kSertypeOps = {
    ddsi_sertype_v0,
    nullptr,  // arg
    st_free,
    st_zero_samples,
    st_realloc_samples,
    st_free_samples,
    st_equal,
    st_hash,
    nullptr,  // type_id: matched by type name (no XTypes type information)
    nullptr,  // type_map
    nullptr,  // type_info
    nullptr,  // derive_sertype: one data representation (XCDR1 written)
    st_serialized_size,
    st_serialize_into,
};

}  // namespace

dds_entity_t create_stream_topic(dds_entity_t participant, StreamKind kind, const char* name, const char* type_name) {
  const TypeInfo& info = info_of(kind);
  auto* st = new Sertype;
  std::memset(&st->c, 0, sizeof st->c);
  st->info = &info;
  ddsi_sertype_init_flags(&st->c, type_name ? type_name : info.type_name, &kSertypeOps, &kSerdataOps,
                          DDSI_SERTYPE_FLAG_TOPICKIND_NO_KEY | DDSI_SERTYPE_FLAG_FIXED_SIZE);
  st->c.allowed_data_representation = DDS_DATA_REPRESENTATION_FLAG_XCDR1 | DDS_DATA_REPRESENTATION_FLAG_XCDR2;
  ddsi_sertype* t = &st->c;
  const dds_entity_t topic = dds_create_topic_sertype(participant, name, &t, nullptr, nullptr, nullptr);
  if (topic < 0) {
    ddsi_sertype_fini(&st->c);
    delete st;
    throw std::runtime_error(std::string("topic ") + name + ": " + dds_strretcode(topic));
  }
  return topic;
}

void set_stream_representation(dds_qos_t* qos, bool writer) {
  const dds_data_representation_id_t both[2] = {DDS_DATA_REPRESENTATION_XCDR1, DDS_DATA_REPRESENTATION_XCDR2};
  dds_qset_data_representation(qos, writer ? 1 : 2, both);
}

std::uint64_t stream_pool_misses() { return pool().misses(); }

std::size_t stream_cdr_size(StreamKind kind) { return 4 + info_of(kind).struct_size; }

std::size_t stream_serialize(StreamKind kind, const void* sample, unsigned char* out) {
  return serialize(info_of(kind), sample, out);
}

bool stream_deserialize(StreamKind kind, const unsigned char* in, std::size_t size, void* sample) {
  const TypeInfo& t = info_of(kind);
  if (size < 4) return false;
  // the payload must carry the whole type (trailing alignment padding allowed)
  return deserialize(t, in, size, sample);
}

}  // namespace dexphase::bridge::dds
