/* beacon.c: a still robot that keeps the decision windows of the swarm in
 * step. It broadcasts its window number (from its own clock, windows of
 * WINDOW_CENTITICKS / 100 ticks) with state BEACON_STATE; robots running
 * bee.c built with -DBEACON end their window when they hear a newer number
 * and leave beacon messages out of their counts; relays (relay.c) carry the
 * number to robots out of its range. LED off, so the camera does not count
 * it. */
#include <kilombo.h>

#include "beacon.h"
#include "check.h"

#ifndef WINDOW_CENTITICKS
#define WINDOW_CENTITICKS 25544UL
#endif

CHECK_RANGE(WINDOW_CENTITICKS, 1, 4294967295LL,
            "decision window in 1/100 kilo_ticks (25544 for 800 loops of 10.3 ms, as in bee.c), "
            "allowed 1..4294967295");

typedef struct {
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    beacon_message(&mydata->message, kilo_uid, (uint32_t)((kilo_ticks * 100UL + 100UL) / WINDOW_CENTITICKS));
    return &mydata->message;
}

static void setup(void) {
    set_motors(0, 0);
    set_color(RGB(0, 0, 0));
}

static void loop(void) {}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_start(setup, loop);
    return 0;
}
