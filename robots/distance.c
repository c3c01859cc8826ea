/* distance.c: a still robot that logs every message it hears with the
 * distance it measured, for the distance experiments (pairs at set
 * distances, or a robot among neighbours). The message callback keeps each
 * message's sender, kilo_ticks, estimate_distance and the raw readings
 * (distance_measurement_t's high_gain and low_gain) in a small queue; the
 * loop prints them, one line each, as CSV:
 *
 *   robot,set_mm,sender,kilo_ticks,distance_mm,high_gain,low_gain
 *   3,40,7,1234,52,812,190
 *
 * (the header once, at setup; SET_MM is the distance the experimenter set,
 * in mm centre to centre, 0 when none was, so that each line says which
 * distance it was logged at). Messages that find the queue full are not
 * logged. It broadcasts its id (still.h), so two of them make a pair that
 * measures both ways. `kilobee calibrate` reads the lines with its built-in
 * format "distance". */
#define DEBUG /* printf goes to the serial port (kilobee: serial.csv) */
#include <kilombo.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <debug.h>
#pragma GCC diagnostic pop

#include "check.h"
#include "still.h"

#ifndef SET_MM /* the set distance to the sender, mm centre to centre (0: none) */
#define SET_MM 0
#endif

CHECK_RANGE(SET_MM, 0, 255, "set distance to the sender in mm centre to centre, allowed 0 (none) ..255");

#define QUEUE 8

typedef struct {
    uint16_t sender;
    uint32_t ticks;
    uint8_t mm;
    int16_t high;
    int16_t low;
} heard_t;

typedef struct {
    heard_t queue[QUEUE];
    volatile uint8_t head; /* next to print */
    volatile uint8_t tail; /* next free */
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    return &mydata->message;
}

static void rx(message_t *m, distance_measurement_t *d) {
    uint8_t next = (uint8_t)((mydata->tail + 1) % QUEUE);
    if (next == mydata->head) return; /* full */
    heard_t *h = &mydata->queue[mydata->tail];
    h->sender = sender_of(m);
    h->ticks = kilo_ticks;
    h->mm = estimate_distance(d);
    h->high = d->high_gain;
    h->low = d->low_gain;
    mydata->tail = next;
}

static void setup(void) {
    set_motors(0, 0);
    set_color(RGB(0, 0, 0));
    id_message(&mydata->message, kilo_uid);
    printf("robot,set_mm,sender,kilo_ticks,distance_mm,high_gain,low_gain\n");
}

static void loop(void) {
    while (mydata->head != mydata->tail) {
        heard_t *h = &mydata->queue[mydata->head];
        printf("%u,%u,%u,%lu,%u,%d,%d\n", (unsigned)kilo_uid, (unsigned)SET_MM, (unsigned)h->sender,
               (unsigned long)h->ticks, (unsigned)h->mm, (int)h->high, (int)h->low);
        mydata->head = (uint8_t)((mydata->head + 1) % QUEUE);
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
