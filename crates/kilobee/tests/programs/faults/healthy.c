/* A healthy program: walks in straight runs and turns from rand_soft,
 * sends its id, and lights red or green by what it last heard; every robot
 * prints a line through the serial port now and then when debug.h exists. */
#include "fault.h"

static void setup(void) {
    set_color(RGB(1, 0, 0));
    mydata->message.type = NORMAL;
    mydata->message.data[0] = (uint8_t)kilo_uid;
    mydata->message.crc = message_crc(&mydata->message);
    set_motors(kilo_straight_left, kilo_straight_right);
}

static void loop(void) {
    mydata->loops++;
    if (mydata->loops % 50 == 0) {
        uint8_t r = rand_soft();
        if (r < 80) {
            set_motors(kilo_turn_left, 0);
        } else if (r < 160) {
            set_motors(0, kilo_turn_right);
        } else {
            set_motors(kilo_straight_left, kilo_straight_right);
        }
    }
}

static void rx(message_t *m, distance_measurement_t *d) {
    (void)d;
    set_color(m->data[0] % 2 ? RGB(0, 1, 0) : RGB(1, 0, 0));
}

int main(void) {
    kilo_init();
    kilo_message_rx = rx;
    start(setup, loop);
    return 0;
}
