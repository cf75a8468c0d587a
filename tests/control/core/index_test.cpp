// TypeSafeIndex: the event, phase and outcome indices of the core do not turn into one
// another, start invalid and compare within their kind.
#include "dexphase/control/core/index.hpp"

#include <gtest/gtest.h>

#include <type_traits>
#include <utility>

#include "dexphase/control/core/phase.hpp"
#include "dexphase/control/core/recorder.hpp"

namespace dexphase::control {
namespace {

// kinds do not convert into each other, and an int becomes an index only explicitly
static_assert(!std::is_convertible_v<EventIndex, PhaseIndex>);
static_assert(!std::is_convertible_v<PhaseIndex, EventIndex>);
static_assert(!std::is_convertible_v<EventIndex, OutcomeIndex>);
static_assert(!std::is_convertible_v<OutcomeIndex, EventIndex>);
static_assert(!std::is_convertible_v<PhaseIndex, OutcomeIndex>);
static_assert(!std::is_convertible_v<OutcomeIndex, PhaseIndex>);
static_assert(!std::is_convertible_v<int, EventIndex>);
static_assert(std::is_constructible_v<EventIndex, int>);
// a record's fields take only their own kind
static_assert(!std::is_assignable_v<decltype(std::declval<Record&>().event)&, PhaseIndex>);
static_assert(!std::is_assignable_v<decltype(std::declval<Record&>().phase)&, EventIndex>);
static_assert(!std::is_assignable_v<decltype(std::declval<Record&>().outcome)&, int>);
static_assert(!std::is_assignable_v<decltype(std::declval<Exit&>().event_name)&, OutcomeIndex>);
// an index is as small and as cheap to copy as the int it replaces (records stay POD-like)
static_assert(sizeof(EventIndex) == sizeof(int));
static_assert(std::is_trivially_copyable_v<PhaseIndex>);

// two kinds never compare, even though both read as ints
template <class A, class B, class = void>
struct comparable : std::false_type {};
template <class A, class B>
struct comparable<A, B, std::void_t<decltype(std::declval<A>() == std::declval<B>())>> : std::true_type {};
static_assert(comparable<EventIndex, EventIndex>::value);
static_assert(!comparable<EventIndex, PhaseIndex>::value);
static_assert(!comparable<OutcomeIndex, EventIndex>::value);

TEST(TypeSafeIndex, DefaultIsInvalidAndReadsAsMinusOne) {
  const EventIndex e;
  EXPECT_FALSE(e.is_valid());
  EXPECT_EQ(static_cast<int>(e), -1);
  EXPECT_EQ(e, EventIndex());
  // a negative int names nothing either
  EXPECT_FALSE(PhaseIndex(-7).is_valid());
  EXPECT_EQ(PhaseIndex(-7), PhaseIndex());
  // the defaults of the core's tables are invalid
  const Record r;
  EXPECT_FALSE(r.event.is_valid());
  EXPECT_FALSE(r.phase.is_valid());
  EXPECT_FALSE(r.phase_to.is_valid());
  EXPECT_FALSE(r.outcome.is_valid());
  const Target t;
  EXPECT_FALSE(t.outcome.is_valid());
}

TEST(TypeSafeIndex, ValidIndicesCompareByPosition) {
  const OutcomeIndex zero(0), two(2);
  EXPECT_TRUE(zero.is_valid());
  EXPECT_TRUE(two.is_valid());
  EXPECT_EQ(static_cast<int>(two), 2);
  EXPECT_EQ(two, OutcomeIndex(2));
  EXPECT_NE(zero, two);
  EXPECT_LT(zero, two);
  EXPECT_LE(two, two);
  EXPECT_GT(two, zero);
  EXPECT_GE(zero, zero);
  EXPECT_LT(OutcomeIndex(), zero);  // invalid sorts first
  // it indexes a table like the int it stands for
  const int table[] = {10, 20, 30};
  EXPECT_EQ(table[EventIndex(1)], 20);
}

}  // namespace
}  // namespace dexphase::control
