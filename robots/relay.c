/* relay.c: a still robot that carries the beacon's window number beyond the
 * beacon's range, as the study's two relay robots did. It keeps the newest
 * window number it has heard in a beacon-format message (state
 * BEACON_STATE, from the beacon or another relay) and broadcasts it in that
 * same format, so bees built with -DBEACON treat it exactly as a beacon:
 * their window ends at a newer number and its messages are left out of
 * their counts. Messages of other robots (bees, still robots) are ignored:
 * only the beacon makes new numbers. Until it has heard one, it sends
 * nothing. LED off, so the camera does not count it. No parameters. */
#include <kilombo.h>

#include "beacon.h"

typedef struct {
    uint8_t heard;       /* a beacon-format message has arrived */
    uint32_t window;     /* the newest window number heard */
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    if (!mydata->heard) return 0;
    beacon_message(&mydata->message, kilo_uid, mydata->window);
    return &mydata->message;
}

static void rx(message_t *m, distance_measurement_t *d) {
    (void)d;
    if (m->data[2] != BEACON_STATE) return;
    uint32_t w = get_window(m);
    if (!mydata->heard || w > mydata->window) mydata->window = w;
    mydata->heard = 1;
}

static void setup(void) {
    set_motors(0, 0);
    set_color(RGB(0, 0, 0));
}

static void loop(void) {}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    kilo_start(setup, loop);
    return 0;
}
