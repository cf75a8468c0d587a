// TypeSafeIndex<Tag>: an index into one kind of table (events, phases, outcomes), as
// Drake's TypeSafeIndex. It is built from an int only explicitly, reads as an int where
// a table is indexed, and never turns into an index of another kind: passing a phase's
// index where an event's is expected does not compile. A default-built index is
// invalid (it names nothing), which replaces the -1 the tables used to share.
#pragma once

#include <type_traits>

namespace dexphase::control {

template <class Tag>
class TypeSafeIndex {
 public:
  // invalid: names no entry
  constexpr TypeSafeIndex() = default;
  constexpr explicit TypeSafeIndex(int value) : value_(value < 0 ? kInvalid : value) {}

  constexpr bool is_valid() const { return value_ >= 0; }
  // the table position (reads as -1 when invalid, as the records always wrote it)
  constexpr operator int() const { return value_; }

  constexpr bool operator==(const TypeSafeIndex& o) const { return value_ == o.value_; }
  constexpr bool operator!=(const TypeSafeIndex& o) const { return value_ != o.value_; }
  constexpr bool operator<(const TypeSafeIndex& o) const { return value_ < o.value_; }
  constexpr bool operator<=(const TypeSafeIndex& o) const { return value_ <= o.value_; }
  constexpr bool operator>(const TypeSafeIndex& o) const { return value_ > o.value_; }
  constexpr bool operator>=(const TypeSafeIndex& o) const { return value_ >= o.value_; }
  // indices of two kinds never compare (through int they otherwise would)
  template <class U, class = std::enable_if_t<!std::is_same_v<U, Tag>>>
  bool operator==(const TypeSafeIndex<U>&) const = delete;
  template <class U, class = std::enable_if_t<!std::is_same_v<U, Tag>>>
  bool operator!=(const TypeSafeIndex<U>&) const = delete;

 private:
  static constexpr int kInvalid = -1;
  int value_ = kInvalid;
};

struct EventTag;
struct PhaseTag;
struct OutcomeTag;

using EventIndex = TypeSafeIndex<EventTag>;      // Task::event_name
using PhaseIndex = TypeSafeIndex<PhaseTag>;      // Task::phases
using OutcomeIndex = TypeSafeIndex<OutcomeTag>;  // Task::outcome_name

}  // namespace dexphase::control
