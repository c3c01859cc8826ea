/* A program without Kilombo's user data: its state is plain globals. */
#include <kilolib.h>

uint16_t loops;

static void setup(void) {}
static void loop(void) { loops++; }

int main(void) {
    kilo_init();
    kilo_start(setup, loop);
    return 0;
}
