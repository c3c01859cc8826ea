/* timing.c: a still robot that measures its own loop, for the loop-timing
 * experiments: every loop it prints
 *
 *   loop num: 3418
 *   ticks: 1972
 *   window: 4
 *
 * (its loop count, kilo_ticks and the loop count over WINDOW_LOOPS), 19
 * bytes of keys as the logged beacon programs printed, so that kilo_ticks
 * against loops gives the loop's duration with that much printing. It
 * broadcasts its id (still.h) as a beacon would. With EXTRA_LINES above 0
 * it prints that many more lines, "pad: 0", to measure a loop with more
 * printing. `kilobee calibrate` reads the records with its built-in format
 * "timing". */
#define DEBUG /* printf goes to the serial port (kilobee: serial.csv) */
#include <kilombo.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <debug.h>
#pragma GCC diagnostic pop

#include "check.h"
#include "still.h"

#ifndef WINDOW_LOOPS /* loops per window number */
#define WINDOW_LOOPS 800
#endif
#ifndef EXTRA_LINES /* lines of "pad: 0" after the record */
#define EXTRA_LINES 0
#endif

CHECK_RANGE(WINDOW_LOOPS, 1, 65535, "loops per window number, allowed 1..65535");
CHECK_RANGE(EXTRA_LINES, 0, 16, "extra lines printed a loop, allowed 0..16");

typedef struct {
    uint32_t loops;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    return &mydata->message;
}

static void setup(void) {
    set_motors(0, 0);
    set_color(RGB(0, 0, 0));
    id_message(&mydata->message, kilo_uid);
}

static void loop(void) {
    mydata->loops++;
    printf("loop num: %lu\n", (unsigned long)mydata->loops);
    printf("ticks: %lu\n", (unsigned long)kilo_ticks);
    printf("window: %lu\n", (unsigned long)(mydata->loops / WINDOW_LOOPS));
#if EXTRA_LINES > 0
    for (uint8_t i = 0; i < EXTRA_LINES; i++) printf("pad: 0\n");
#endif
}

int main(void) {
    kilo_init();
    debug_init();
    kilo_message_tx = tx;
    kilo_start(setup, loop);
    return 0;
}
