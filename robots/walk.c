/* walk.c: the persistent random walk of the study, alone (every robot walks;
 * for contact networks and percolation; the walk itself is in walk.h). The
 * LED is white. Builds for kilobee's emulator and for the Kilobot
 * (ATmega328P). */
#include <kilombo.h>

#include "walk.h"

typedef struct {
    walk_t walk;
    uint32_t last_tick;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) { return &mydata->message; }

static void setup(void) {
    set_color(RGB(1, 1, 1));
    mydata->message.type = NORMAL;
    mydata->message.data[0] = (uint8_t)(kilo_uid & 0xff);
    mydata->message.data[1] = (uint8_t)(kilo_uid >> 8);
    mydata->message.crc = message_crc(&mydata->message);
    mydata->last_tick = kilo_ticks;
    spinup_motors();
    walk_straight(&mydata->walk);
}

static void loop(void) {
    if (kilo_ticks != mydata->last_tick) {
        mydata->last_tick = kilo_ticks;
        walk_tick(&mydata->walk);
    }
}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_start(setup, loop);
    return 0;
}
