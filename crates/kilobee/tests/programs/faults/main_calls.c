/* kilolib calls from main() before kilo_start, as robot programs make them:
 * the LED and the random generator are the robot's already. Robots whose
 * first hardware random byte is odd light blue in main and keep it. */
#include "fault.h"

static uint8_t first;

static void setup(void) {}

static void loop(void) { mydata->loops++; }

int main(void) {
    kilo_init();
    first = rand_hard();
    set_color(first & 1 ? RGB(0, 0, 1) : RGB(1, 0, 0));
    start(setup, loop);
    return 0;
}
