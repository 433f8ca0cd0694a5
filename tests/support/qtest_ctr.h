#pragma once
// QtTest and ctrsense's named enums (DeviceState, MotionState, EstimateStatus, CosseratStatus,
// Scheme, EstimatorModel, RigRole, ...): include this header in every test that QCOMPAREs one.
//
// The trap it closes: on a failing QCOMPARE(a, b) QtTest prints both values through an
// unqualified toString(a) inside namespace QTest, expecting a char* from new[] that it
// delete[]s afterwards. For our enums argument-dependent lookup finds ctr::toString(E) (or
// ctr::devices::toString(E)), a non-template that beats QTest's toString templates and returns
// a string literal: QtTest then delete[]s a literal and the test crashes instead of printing
// the two names. Overloading toString in QTest cannot win (an overload taking E by const
// reference is ambiguous with ours by value), so this header gives QTest::qCompare a more
// specialised overload for any enum that has such a name function: it compares as QtTest does
// and prints the names through qstrdup (which QtTest may delete[]), e.g.
//   Actual   (dev.state()): Stopped
//   Expected (DeviceState::Running): Running
// (tst_qtest_ctr proves it on each enum, in a child process.)
//
// Header-only, no Qt type of ours: core tests (without the devices library) include it as well.

#include <QtTest>

#include <concepts>
#include <type_traits>

namespace ctr::test {

/// The name of an enum value by ctrsense's own toString (found by argument-dependent lookup in
/// the enum's namespace).
template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
    { toString(e) } -> std::convertible_to<const char*>;
};

template <NamedEnum E>
char* qtestName(E e) {
    // qstrdup: QtTest delete[]s what toString gives it.
    return qstrdup(toString(e));
}

}  // namespace ctr::test

namespace QTest {

template <ctr::test::NamedEnum E>
inline bool qCompare(const E& t1, const E& t2, const char* actual, const char* expected,
                     const char* file, int line) {
    return compare_helper(
        t1 == t2, "Compared values are not the same",
        [&t1]() -> const char* { return ctr::test::qtestName(t1); },
        [&t2]() -> const char* { return ctr::test::qtestName(t2); }, actual, expected, file, line);
}

}  // namespace QTest
