/* exit(STATUS) in loop() (STATUS from the scenario's defines, default 0). */
#include <stdlib.h>

#include "fault.h"

#ifndef STATUS
#define STATUS 0
#endif

static void setup(void) { set_color(RGB(1, 0, 0)); }

static void loop(void) {
    if (faulting()) {
        exit(STATUS);
    }
    mydata->loops++;
}

int main(void) {
    start(setup, loop);
    return 0;
}
