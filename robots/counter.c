/* counter.c: the calibration experiments' central robot. Still; it counts,
 * per decision window (WINDOW_CENTITICKS as in bee.c), the messages it
 * receives from each sender and the distinct senders heard, leaving
 * beacon-format messages (state BEACON_STATE: the beacon and relays) out.
 * At each window's end it prints one line on the serial port,
 *
 *   window 3 heard 27 robots 118 messages
 *
 * (the window that ended, the distinct senders, their messages), with
 * PER_SENDER defined followed by one line per sender in the order first
 * heard, "window 3 robot 12 messages 4", and shows the distinct count on
 * its LED as botsseen.c does: red 0-3, green 4-7, blue 8-11, white 12 or
 * more (bins of LED_BIN robots). Every message is handled as it arrives
 * (none is lost to a one-message buffer) and counted whatever its
 * estimated distance up to MAX_DISTANCE_MM. It broadcasts its id as its
 * neighbours (still.c) do, so the channel carries what it did around the
 * real counter. With BEACON defined its windows follow the beacon's window
 * number instead of its own clock, as bee.c's do. */
#define DEBUG /* printf goes to the serial port (kilobee: serial.csv) */
#include <kilombo.h>

/* kilolib's debug.h defines a function with an unused parameter. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <debug.h>
#pragma GCC diagnostic pop

#include "beacon.h"
#include "check.h"
#include "still.h"

#ifndef WINDOW_CENTITICKS   /* window length in 1/100 ticks, as bee.c */
#define WINDOW_CENTITICKS 25544UL
#endif
#ifndef MAX_DISTANCE_MM     /* messages estimated farther are not counted; 255: all */
#define MAX_DISTANCE_MM 255
#endif
#ifndef MAX_SENDERS         /* distinct senders remembered per window */
#define MAX_SENDERS 64
#endif
#ifndef LED_BIN             /* robots per LED colour */
#define LED_BIN 4
#endif

CHECK_RANGE(WINDOW_CENTITICKS, 1, 4294967295LL,
            "window in 1/100 kilo_ticks (25544 for 800 loops of 10.3 ms, as in bee.c), allowed 1..4294967295");
CHECK_RANGE(MAX_DISTANCE_MM, 0, 255, "counting distance in mm (as estimate_distance returns), allowed 0..255");
CHECK_RANGE(MAX_SENDERS, 1, 255, "distinct senders remembered per window, allowed 1..255");
CHECK_RANGE(LED_BIN, 1, 63, "robots per LED colour bin, allowed 1..63");

#define WINDOW_OF(t) ((uint32_t)(((t) * 100UL + 100UL) / WINDOW_CENTITICKS))

typedef struct {
    uint8_t senders;         /* distinct senders this window */
    uint8_t shown;           /* distinct senders of the last window (LED) */
    uint16_t messages;       /* messages counted this window */
    uint16_t sender[MAX_SENDERS];
    uint16_t from[MAX_SENDERS];  /* messages of each */
    uint32_t window;
    uint32_t heard_window;   /* newest beacon window number heard (BEACON) */
    uint32_t last_tick;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    return &mydata->message;
}

/* Counts one message of `id`; a sender beyond MAX_SENDERS counts in the
 * messages but not among the distinct senders. */
static void count(uint16_t id) {
    if (mydata->messages < UINT16_MAX) mydata->messages++;
    for (uint8_t i = 0; i < mydata->senders; i++) {
        if (mydata->sender[i] == id) {
            if (mydata->from[i] < UINT16_MAX) mydata->from[i]++;
            return;
        }
    }
    if (mydata->senders < MAX_SENDERS) {
        mydata->sender[mydata->senders] = id;
        mydata->from[mydata->senders] = 1;
        mydata->senders++;
    }
}

static void rx(message_t *m, distance_measurement_t *d) {
    if (m->data[2] == BEACON_STATE) {
#ifdef BEACON
        uint32_t w = get_window(m);
        if (w > mydata->heard_window) mydata->heard_window = w;
#endif
        return;
    }
    /* 16 bits: with MAX_DISTANCE_MM 255 an 8-bit comparison is always false,
     * which -Wextra reports. */
    uint16_t mm = estimate_distance(d);
    if (mm > MAX_DISTANCE_MM) return;
    count(sender_of(m));
}

static void show(void) {
    switch (mydata->shown / LED_BIN) {
    case 0: set_color(RGB(1, 0, 0)); break;
    case 1: set_color(RGB(0, 1, 0)); break;
    case 2: set_color(RGB(0, 0, 1)); break;
    default: set_color(RGB(1, 1, 1)); break;
    }
}

/* Prints the window that ended and starts the next. */
static void end_of_window(void) {
    printf("window %lu heard %u robots %u messages\n", (unsigned long)mydata->window, (unsigned)mydata->senders,
           (unsigned)mydata->messages);
#ifdef PER_SENDER
    for (uint8_t i = 0; i < mydata->senders; i++) {
        printf("window %lu robot %u messages %u\n", (unsigned long)mydata->window, (unsigned)mydata->sender[i],
               (unsigned)mydata->from[i]);
    }
#endif
    mydata->shown = mydata->senders;
    mydata->senders = 0;
    mydata->messages = 0;
    show();
}

static void setup(void) {
    set_motors(0, 0);
    id_message(&mydata->message, kilo_uid);
    mydata->window = WINDOW_OF(kilo_ticks);
    mydata->heard_window = mydata->window;
    mydata->last_tick = kilo_ticks;
    show();
}

static void loop(void) {
#ifdef BEACON
    uint32_t w = mydata->heard_window;
#else
    /* Windows change only with the clock. */
    if (kilo_ticks == mydata->last_tick) return;
    mydata->last_tick = kilo_ticks;
    uint32_t w = WINDOW_OF(kilo_ticks);
#endif
    if (w > mydata->window) {
        end_of_window();
        mydata->window = w;
    }
}

int main(void) {
    kilo_init();
    debug_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    kilo_start(setup, loop);
    return 0;
}
