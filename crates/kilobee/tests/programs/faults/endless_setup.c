/* An endless loop in setup() of robot FAULT_ROBOT. */
#include "fault.h"

static void setup(void) {
    set_color(RGB(1, 0, 0));
    while (kilo_uid == FAULT_ROBOT) {
        mydata->spin++;
    }
}

static void loop(void) { mydata->loops++; }

int main(void) {
    start(setup, loop);
    return 0;
}
