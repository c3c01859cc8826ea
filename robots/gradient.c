/* gradient.c: a hop-count gradient, a program that is not the bee rule.
 * Still robots (motors off). Robot SEED_UID holds 0; every other robot holds
 * 1 + the smallest value it has heard from robots estimated within
 * GRADIENT_MAX_MM, starting with no value (GRADIENT_NONE). A robot with a
 * value broadcasts it (data[0..1] its id, data[2..3] the value, least
 * significant byte first); one without sends nothing. Values only decrease,
 * so with robots at rest each ends at its hop count from the seed.
 *
 * LED by value: 0 white; then red, green, blue in turn by value mod 3
 * (1 red, 2 green, 3 blue, 4 red, ...); off while it has no value. The
 * default GRADIENT_MAX_MM, 100 mm, is the Kilobot's IR range of about 10 cm
 * (kilobee's ir.range): every message received counts; a smaller value
 * makes the hops shorter. */
#include <kilombo.h>

#include "check.h"

#ifndef SEED_UID            /* the robot that holds 0 */
#define SEED_UID 0
#endif
#ifndef GRADIENT_MAX_MM     /* messages estimated farther are ignored, mm */
#define GRADIENT_MAX_MM 100
#endif

CHECK_RANGE(SEED_UID, 0, 65535, "kilo_uid of the robot that holds 0, allowed 0..65535");
CHECK_RANGE(GRADIENT_MAX_MM, 0, 255, "neighbour distance in mm (as estimate_distance returns), allowed 0..255");

#define GRADIENT_NONE 0xffffu

typedef struct {
    uint16_t value;          /* hops from the seed, GRADIENT_NONE before any */
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static void show(void) {
    uint16_t v = mydata->value;
    if (v == GRADIENT_NONE) {
        set_color(RGB(0, 0, 0));
    } else if (v == 0) {
        set_color(RGB(1, 1, 1));
    } else {
        switch (v % 3) {
        case 1: set_color(RGB(1, 0, 0)); break;
        case 2: set_color(RGB(0, 1, 0)); break;
        default: set_color(RGB(0, 0, 1)); break;
        }
    }
}

static message_t *tx(void) {
    if (mydata->value == GRADIENT_NONE) return 0;
    message_t *m = &mydata->message;
    m->type = NORMAL;
    m->data[0] = (uint8_t)(kilo_uid & 0xff);
    m->data[1] = (uint8_t)(kilo_uid >> 8);
    m->data[2] = (uint8_t)(mydata->value & 0xff);
    m->data[3] = (uint8_t)(mydata->value >> 8);
    m->crc = message_crc(m);
    return m;
}

static void rx(message_t *m, distance_measurement_t *d) {
    if (estimate_distance(d) > GRADIENT_MAX_MM) return;
    uint16_t heard = (uint16_t)(m->data[2] | ((uint16_t)m->data[3] << 8));
    /* Below GRADIENT_NONE - 1, so heard + 1 is a value. */
    if (heard < GRADIENT_NONE - 1 && heard + 1u < mydata->value) {
        mydata->value = (uint16_t)(heard + 1u);
        show();
    }
}

static void setup(void) {
    set_motors(0, 0);
    mydata->value = kilo_uid == SEED_UID ? 0 : GRADIENT_NONE;
    show();
}

static void loop(void) {}

#ifdef SIMULATOR
#include <stdio.h>
/* The simulator's status text (Kilombo's botinfo; kilobee records it with
 * the trajectory). */
static char botinfo_text[32];
static char *botinfo(void) {
    if (mydata->value == GRADIENT_NONE) {
        snprintf(botinfo_text, sizeof botinfo_text, "gradient none");
    } else {
        snprintf(botinfo_text, sizeof botinfo_text, "gradient %u", (unsigned)mydata->value);
    }
    return botinfo_text;
}
#endif

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    SET_CALLBACK(botinfo, botinfo);
    kilo_start(setup, loop);
    return 0;
}
