// Event bookkeeping (paper Sec. 2.4) on scripted sequences of contact events, independent of any
// dynamics: the System tests (system_test.cpp) produce the same sequences from real collisions.
#include <gtest/gtest.h>

#include "dem/events.hpp"

namespace agglo::dem {
namespace {

RawContactEvent formed(double t, std::uint32_t i, std::uint32_t j, std::uint32_t ai = 1, std::uint32_t aj = 1,
                       double vn = 0.3) {
  RawContactEvent e;
  e.kind = RawContactEvent::Kind::formed;
  e.time = t;
  e.i = i;
  e.j = j;
  e.size_i = ai;
  e.size_j = aj;
  e.impact_normal_velocity = vn;
  return e;
}

RawContactEvent broken(double t, std::uint32_t i, std::uint32_t j, double formed_at, bool splits,
                       std::uint32_t before = 2, double last_hit = -1e300) {
  RawContactEvent e;
  e.kind = RawContactEvent::Kind::broken;
  e.time = t;
  e.i = i;
  e.j = j;
  e.formed_at = formed_at;
  e.splits = splits;
  e.size_before = before;
  e.fragment_i = before - 1;
  e.fragment_j = 1;
  e.last_hit_time = last_hit;
  return e;
}

TEST(Events, ShortContactIsARebound) {
  EventRecorder r;
  r.record(formed(1.0, 0, 1, 1, 1, 0.7));
  r.decide(1.001);
  EXPECT_EQ(r.counters().collisions, 1u);
  EXPECT_EQ(r.undecided(), 1u);
  r.record(broken(1.002, 0, 1, 1.0, true));
  EXPECT_EQ(r.counters().rebounds, 1u);
  EXPECT_EQ(r.counters().sticking, 0u);
  EXPECT_EQ(r.counters().breakages, 0u);  // a rebound is not a breakage even though it separates
  EXPECT_EQ(r.collisions()[0].outcome, ContactOutcome::rebound);
  EXPECT_NEAR(r.collisions()[0].contact_duration, 0.002, 1e-15);
  EXPECT_EQ(r.collisions()[0].impact_normal_velocity, 0.7);
  EXPECT_EQ(r.check_consistency(), "");
}

TEST(Events, ContactLastingTauCIsSticking) {
  EventRecorder r;  // tau_C = 0.005
  r.record(formed(1.0, 3, 4, 2, 1));
  r.decide(1.0049);
  EXPECT_EQ(r.counters().sticking, 0u);
  r.decide(1.005);
  EXPECT_EQ(r.counters().sticking, 1u);
  EXPECT_EQ(r.undecided(), 0u);
  EXPECT_EQ(r.collisions()[0].size_i, 2u);
  // When this bond breaks later and splits the agglomerate, it is a breakage; the hit that made it
  // (at its formation) does not count as the cause.
  r.record(broken(2.0, 3, 4, 1.0, true, 3, 1.0));
  EXPECT_EQ(r.counters().breakages, 1u);
  EXPECT_EQ(r.counters().shear_breakages, 1u);
  EXPECT_NEAR(r.collisions()[0].contact_duration, 1.0, 1e-15);
  EXPECT_EQ(r.counters().collisions, r.counters().sticking + r.counters().rebounds);
  EXPECT_EQ(r.check_consistency(), "");
}

TEST(Events, BreakageOfADoubletByAThirdParticleIsCollisionInduced) {
  EventRecorder r;
  // Doublet 0-1 exists since t = 0; particle 2 hits 1 at t = 5 and rebounds; 0-1 breaks at 5.002.
  r.record(formed(5.0, 1, 2, 2, 1, 1.5));
  r.record(broken(5.0015, 1, 2, 5.0, true, 3, 5.0));
  r.record(broken(5.002, 0, 1, 0.0, true, 2, 5.0));
  EXPECT_EQ(r.counters().collisions, 1u);
  EXPECT_EQ(r.counters().rebounds, 1u);
  EXPECT_EQ(r.counters().breakages, 1u);
  EXPECT_EQ(r.counters().collision_breakages, 1u);
  ASSERT_EQ(r.breakages().size(), 1u);
  EXPECT_EQ(r.breakages()[0].mechanism, BreakageMechanism::collision);
  EXPECT_EQ(r.breakages()[0].particle_i, 0u);
  EXPECT_EQ(r.check_consistency(), "");
}

TEST(Events, BreakageWithoutARecentHitIsShearInduced) {
  EventOptions o;
  o.collision_window = 0.01;
  EventRecorder r(o);
  r.record(broken(5.0, 0, 1, 0.0, true, 2, 4.98));  // hit 0.02 ago: outside the window
  r.record(broken(6.0, 2, 3, 0.0, true, 2, 5.995));  // hit 0.005 ago: inside
  EXPECT_EQ(r.counters().shear_breakages, 1u);
  EXPECT_EQ(r.counters().collision_breakages, 1u);
  // A bond that breaks without splitting (the agglomerate holds together through a loop) is no breakage.
  r.record(broken(7.0, 4, 5, 0.0, false, 5));
  EXPECT_EQ(r.counters().breakages, 2u);
  EXPECT_EQ(r.counters().bond_ruptures, 3u);
  EXPECT_EQ(r.check_consistency(), "");
}

TEST(Events, InternalContactsAreNotCollisions) {
  EventRecorder r;
  RawContactEvent e = formed(1.0, 0, 2, 3, 3);
  e.internal = true;
  r.record(e);
  EXPECT_EQ(r.counters().collisions, 0u);
  EXPECT_EQ(r.counters().internal_contacts, 1u);
  EXPECT_EQ(r.check_consistency(), "");
}

// The agglomerate that broke is the side of the trigger collision holding hit_particle, whichever
// index the collision gave it; its sizes are those just before the hit.
TEST(Events, BreakageIsAttributedToTheSideThatWasHit) {
  EventRecorder r;
  r.record(formed(2.0, 4, 9, 1, 3));  // a singlet (4) hits a triplet (9 is its member)
  RawContactEvent e = broken(2.004, 9, 10, 1.0, true, 4, 2.0);
  e.hit_particle = 9;
  r.record(e);
  ASSERT_EQ(r.breakages().size(), 1u);
  const BreakageEvent& b = r.breakages()[0];
  EXPECT_EQ(b.mechanism, BreakageMechanism::collision);
  EXPECT_EQ(b.hit_particle, 9u);
  BreakageAttribution a = attribute_breakage(b, r.collisions());
  EXPECT_EQ(a.trigger, 0);
  EXPECT_EQ(a.target_size, 3u);  // not size_before = 4 (the singlet still attached)
  EXPECT_EQ(a.hitter_size, 1);
  // a stale hint (a collision of another particle) is not trusted
  a = attribute_breakage(b, r.collisions(), 5);
  EXPECT_EQ(a.trigger, 0);
}

TEST(Events, TriggerIsTheLatestHitUpToTheBreak) {
  EventRecorder r;
  r.record(formed(2.0, 3, 7, 2, 1));  // 3 of a doublet hit by singlet 7: the trigger
  RawContactEvent e = broken(2.003, 3, 8, 1.0, true, 3, 2.0);
  e.hit_particle = 3;
  r.record(e);
  r.record(formed(2.0035, 3, 11, 2, 1));  // hit again after the break, in the same step
  const BreakageEvent& b = r.breakages()[0];
  const BreakageAttribution a = attribute_breakage(b, r.collisions(), 1);  // the hint is the later hit
  EXPECT_EQ(a.trigger, 0);
  EXPECT_EQ(a.target_size, 2u);
  EXPECT_EQ(a.hitter_size, 1);
}

// The bond's own forming contact is no hit: singlet 4 sticks to doublet member 9 (bond 4-9), and
// when that bond breaks by a later hit not in the log, the forming collision (in which 4 was a
// singlet) must not be taken as the trigger, or the target would come out a singlet.
TEST(Events, TheBondsOwnFormingContactIsNoTrigger) {
  EventRecorder r;
  r.record(formed(2.0, 4, 9, 1, 2));
  RawContactEvent e = broken(3.0, 4, 9, 2.0, true, 3, 2.999);
  e.hit_particle = 4;
  r.record(e);
  const BreakageEvent& b = r.breakages()[0];
  EXPECT_EQ(b.mechanism, BreakageMechanism::collision);
  for (const std::int64_t hint : {std::int64_t{-1}, std::int64_t{0}}) {
    const BreakageAttribution a = attribute_breakage(b, r.collisions(), hint);
    EXPECT_EQ(a.trigger, -1) << hint;
    EXPECT_EQ(a.target_size, 3u) << hint;
    EXPECT_EQ(a.hitter_size, -1) << hint;
  }
}

TEST(Events, ShearBreakageHasNoTriggerAndTheWholeBodyAsTarget) {
  EventRecorder r;
  r.record(formed(1.0, 0, 5, 1, 2));
  RawContactEvent e = broken(2.0, 5, 6, 1.5, true, 3, 1.0);  // last hit 1.0 before the bond formed
  e.hit_particle = 5;
  r.record(e);
  const BreakageEvent& b = r.breakages()[0];
  EXPECT_EQ(b.mechanism, BreakageMechanism::shear);
  EXPECT_EQ(b.hit_particle, no_particle);
  const BreakageAttribution a = attribute_breakage(b, r.collisions());
  EXPECT_EQ(a.trigger, -1);
  EXPECT_EQ(a.target_size, 3u);
  EXPECT_EQ(a.hitter_size, -1);
}

TEST(Events, OptionsAreValidated) {
  EventOptions o;
  o.critical_contact_time = 0.0;
  EXPECT_THROW(EventRecorder{o}, std::invalid_argument);
  o = EventOptions{};
  o.collision_window = -1.0;
  EXPECT_THROW(EventRecorder{o}, std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
