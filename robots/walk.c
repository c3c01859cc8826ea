/* walk.c: the persistent random walk of the study, alone (every robot walks;
 * for contact networks and percolation). Go straight for a random time
 * (exponential, mean STRAIGHT_MEAN_TICKS), then turn left or right (equal
 * odds) for a short or a long turn (equal odds); repeat. The LED is white.
 * Builds for kilobee's emulator and for the Kilobot (ATmega328P). */
#include <kilombo.h>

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
    uint8_t turning;   /* 0 straight, 1 left, 2 right */
    uint16_t left;     /* ticks left in this turn */
    uint32_t last_tick;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

/* A 16-bit random number from two bytes. */
static uint16_t rand16(void) { return (uint16_t)(((uint16_t)rand_soft() << 8) | rand_soft()); }

static void go_straight(void) {
    mydata->turning = 0;
    set_motors(kilo_straight_left, kilo_straight_right);
}

static void start_turn(void) {
    uint8_t r = rand_soft();
    mydata->turning = (r & 1) ? 2 : 1;
    mydata->left = (r & 2) ? LONG_TURN_TICKS : SHORT_TURN_TICKS;
    if (mydata->turning == 1) {
        set_motors(kilo_turn_left, 0);
    } else {
        set_motors(0, kilo_turn_right);
    }
}

static message_t *tx(void) { return &mydata->message; }

static void setup(void) {
    set_color(RGB(1, 1, 1));
    mydata->message.type = NORMAL;
    mydata->message.data[0] = (uint8_t)(kilo_uid & 0xff);
    mydata->message.data[1] = (uint8_t)(kilo_uid >> 8);
    mydata->message.crc = message_crc(&mydata->message);
    mydata->last_tick = kilo_ticks;
    spinup_motors();
    go_straight();
}

static void loop(void) {
    if (kilo_ticks == mydata->last_tick) {
        return;
    }
    mydata->last_tick = kilo_ticks;
    if (mydata->turning) {
        if (--mydata->left == 0) {
            go_straight();
        }
    } else if (rand16() < (uint16_t)(65536UL / STRAIGHT_MEAN_TICKS)) {
        /* Each tick ends the straight run with probability 1 / mean: the
         * run's length is geometric, the exponential of whole ticks. */
        start_turn();
    }
}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_start(setup, loop);
    return 0;
}
