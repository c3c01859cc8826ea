/* walk.h: the persistent random walk of the study, shared by walk.c and
 * bee.c. Go straight for a random time (each tick ends the run with
 * probability 1 / STRAIGHT_MEAN_TICKS: geometric, the exponential of whole
 * ticks), then turn left or right (equal odds) for a short or a long turn
 * (equal odds); repeat. Call walk_tick once per kilo_ticks tick. */
#ifndef ROBOTS_WALK_H
#define ROBOTS_WALK_H

#include <kilolib.h>

/* Durations in kilo_ticks (31 per second): 3.8 s, 2.8 s, 5.8 s. */
#ifndef STRAIGHT_MEAN_TICKS
#define STRAIGHT_MEAN_TICKS 118
#endif
#ifndef SHORT_TURN_TICKS
#define SHORT_TURN_TICKS 87
#endif
#ifndef LONG_TURN_TICKS
#define LONG_TURN_TICKS 180
#endif

typedef struct {
    uint8_t turning; /* 0 straight, 1 left, 2 right */
    uint16_t left;   /* ticks left in the turn */
} walk_t;

/* A 16-bit random number from two bytes. */
static inline uint16_t rand16(void) { return (uint16_t)(((uint16_t)rand_soft() << 8) | rand_soft()); }

static inline void walk_straight(walk_t *w) {
    w->turning = 0;
    set_motors(kilo_straight_left, kilo_straight_right);
}

static inline void walk_tick(walk_t *w) {
    if (w->turning) {
        if (--w->left == 0) walk_straight(w);
    } else if (rand16() < (uint16_t)(65536UL / STRAIGHT_MEAN_TICKS)) {
        uint8_t r = rand_soft();
        w->turning = (r & 1) ? 2 : 1;
        w->left = (r & 2) ? LONG_TURN_TICKS : SHORT_TURN_TICKS;
        if (w->turning == 1) {
            set_motors(kilo_turn_left, 0);
        } else {
            set_motors(0, kilo_turn_right);
        }
    }
}

#endif
