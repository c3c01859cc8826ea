/* An endless loop in loop(). */
#include "fault.h"

static void setup(void) { set_color(RGB(1, 0, 0)); }

static void loop(void) {
    if (faulting()) {
        for (;;) {
            mydata->spin++;
        }
    }
    mydata->loops++;
}

int main(void) {
    start(setup, loop);
    return 0;
}
