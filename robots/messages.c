/* messages.c: a still robot of the message-rate experiments. It broadcasts
 * its id (still.h) like its neighbours and counts what it hears the way the
 * logged experiments' programs did: the message callback keeps one flag and
 * the last sender, and each loop that finds the flag set counts one loop
 * with a message (two messages between loops count once, and the sender
 * printed is the last one). Every loop prints one record of five lines on
 * the serial port,
 *
 *   robot: 12
 *   last sender: 7
 *   loop: 3418
 *   kilo_ticks: 1972
 *   loops with rx: 291
 *
 * (the robot's id, the last sender, 65535 before any; its loop count; the
 * clock; its loops with a message), 43 bytes of keys as the logged programs
 * printed, so a loop costs the same serial time on the robot. No
 * parameters. `kilobee calibrate` reads these records with its built-in
 * format "messages". */
#define DEBUG /* printf goes to the serial port (kilobee: serial.csv) */
#include <kilombo.h>

/* kilolib's debug.h defines a function with an unused parameter. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <debug.h>
#pragma GCC diagnostic pop

#include "still.h"

#define NO_SENDER 65535u

typedef struct {
    volatile uint8_t new_message; /* set by rx, cleared by the loop */
    volatile uint16_t last_sender;
    uint32_t loops;
    uint32_t heard; /* loops that found a message */
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    return &mydata->message;
}

static void rx(message_t *m, distance_measurement_t *d) {
    (void)d;
    mydata->last_sender = sender_of(m);
    mydata->new_message = 1;
}

static void setup(void) {
    set_motors(0, 0);
    set_color(RGB(0, 0, 0));
    id_message(&mydata->message, kilo_uid);
    mydata->last_sender = NO_SENDER;
}

static void loop(void) {
    mydata->loops++;
    if (mydata->new_message) {
        mydata->heard++;
        mydata->new_message = 0;
    }
    printf("robot: %u\n", (unsigned)kilo_uid);
    printf("last sender: %u\n", (unsigned)mydata->last_sender);
    printf("loop: %lu\n", (unsigned long)mydata->loops);
    printf("kilo_ticks: %lu\n", (unsigned long)kilo_ticks);
    printf("loops with rx: %lu\n", (unsigned long)mydata->heard);
}

int main(void) {
    kilo_init();
    debug_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    kilo_start(setup, loop);
    return 0;
}
