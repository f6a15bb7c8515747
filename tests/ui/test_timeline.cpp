// The playback clock (ui/timeline.h) without a window: time -> frame at a speed, pause, scrub,
// loop, and the ends of a sequence.
#include <gtest/gtest.h>

#include <cmath>

#include "ui/timeline.h"

using pd::ui::PlaybackClock;

TEST(PlaybackClock, TimeToFrameAtASpeed) {
  PlaybackClock c;
  c.set_length(100, 25.0);  // 4 s
  EXPECT_DOUBLE_EQ(c.duration(), 4.0);
  EXPECT_FALSE(c.playing());
  EXPECT_FALSE(c.advance(1.0));  // paused: time stands
  EXPECT_EQ(c.frame(), 0);
  c.play();
  EXPECT_TRUE(c.advance(0.5));  // 0.5 s at 25 fps
  EXPECT_EQ(c.frame(), 12);
  EXPECT_FALSE(c.advance(0.01));  // 12.25 -> 12.5: same frame
  c.set_speed(2.0);
  c.advance(0.5);  // + 1 s of sequence time
  EXPECT_EQ(c.frame(), 37);
  c.set_speed(0.25);
  c.advance(0.4);  // + 0.1 s
  EXPECT_EQ(c.frame(), 40);
  c.set_speed(100.0);
  EXPECT_DOUBLE_EQ(c.speed(), PlaybackClock::kMaxSpeed);
  c.set_speed(0.0);
  EXPECT_DOUBLE_EQ(c.speed(), PlaybackClock::kMinSpeed);
  c.set_speed(NAN);
  EXPECT_DOUBLE_EQ(c.speed(), 1.0);
  EXPECT_FALSE(c.advance(-1.0));
  EXPECT_FALSE(c.advance(NAN));
  EXPECT_EQ(c.frame(), 40);
}

TEST(PlaybackClock, PauseAndScrub) {
  PlaybackClock c;
  c.set_length(30, 30.0);
  c.play();
  c.advance(0.2);
  EXPECT_EQ(c.frame(), 6);
  c.pause();
  c.advance(5.0);
  EXPECT_EQ(c.frame(), 6);
  c.seek(20);  // scrubbing while paused stays paused
  EXPECT_EQ(c.frame(), 20);
  EXPECT_FALSE(c.playing());
  c.seek(1000);
  EXPECT_EQ(c.frame(), 29);
  c.seek(-3);
  EXPECT_EQ(c.frame(), 0);
  c.seek_seconds(0.5);
  EXPECT_EQ(c.frame(), 15);
  c.seek_seconds(99.0);
  EXPECT_EQ(c.frame(), 29);
  for (int i = 0; i < 30; ++i) {  // every frame index survives seek (no rounding below i)
    c.seek(i);
    EXPECT_EQ(c.frame(), i);
  }
  c.toggle();
  EXPECT_TRUE(c.playing());
  c.seek(3);  // scrubbing while playing keeps playing from there
  EXPECT_TRUE(c.playing());
  c.advance(1.0 / 30.0 + 1e-6);
  EXPECT_EQ(c.frame(), 4);
}

TEST(PlaybackClock, LoopsOrStopsAtTheEnd) {
  PlaybackClock c;
  c.set_length(10, 10.0);  // 1 s
  c.play();
  c.advance(2.35);  // loops: 0.35 s
  EXPECT_TRUE(c.playing());
  EXPECT_EQ(c.frame(), 3);
  c.step(-5);  // steps wrap while looping
  EXPECT_EQ(c.frame(), 8);
  c.step(3);
  EXPECT_EQ(c.frame(), 1);

  c.set_loop(false);
  c.advance(5.0);  // past the end: the last frame, paused
  EXPECT_EQ(c.frame(), 9);
  EXPECT_FALSE(c.playing());
  c.step(4);
  EXPECT_EQ(c.frame(), 9);
  c.play();  // at the end of a non-looping clock: from the start
  EXPECT_EQ(c.frame(), 0);
  EXPECT_TRUE(c.playing());
}

TEST(PlaybackClock, EmptyAndResizedSequences) {
  PlaybackClock c;
  c.play();
  EXPECT_FALSE(c.playing());  // nothing to play
  EXPECT_FALSE(c.advance(1.0));
  EXPECT_EQ(c.frame(), 0);
  c.set_length(50, -1.0);  // a bad rate reads as 30
  EXPECT_DOUBLE_EQ(c.fps(), 30.0);
  c.seek(40);
  c.set_length(60, 30.0);  // still inside: kept
  EXPECT_EQ(c.frame(), 40);
  c.set_length(20, 30.0);  // outside: back to the start
  EXPECT_EQ(c.frame(), 0);
  c.play();
  c.set_length(0, 30.0);
  EXPECT_FALSE(c.playing());
}
