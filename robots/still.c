/* still.c: one of the still robots of the calibration experiments, placed
 * around the counting robot (counter.c). Motors off; it broadcasts its id
 * (still.h) in every message slot. LED off: in those experiments the camera
 * and the experimenter read only the counting robot's LED, and an unlit
 * robot is not a blob to count (with a model it is counted uncommitted). No
 * parameters. */
#include <kilombo.h>

#include "still.h"

typedef struct {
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

static void loop(void) {}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_start(setup, loop);
    return 0;
}
