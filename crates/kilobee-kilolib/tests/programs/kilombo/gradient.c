/* A hop-count gradient written the Kilombo way: REGISTER_USERDATA, callbacks
 * set in main, simulator-only callbacks under #ifdef SIMULATOR, and the JSON
 * state in a file of its own. */
#include <kilombo.h>

#include "gradient.h"

REGISTER_USERDATA(USERDATA)

#ifdef SIMULATOR
#include <jansson.h>
json_t *json_state(void);

char *botinfo(void) {
    return mydata->hops == 0 ? "source" : "relay";
}
#endif

message_t *message_tx(void) {
    mydata->msg.data[0] = mydata->hops;
    mydata->msg.type = NORMAL;
    mydata->msg.crc = message_crc(&mydata->msg);
    return &mydata->msg;
}

void message_rx(message_t *m, distance_measurement_t *d) {
    (void)d;
    if (m->data[0] < 255 && m->data[0] + 1 < mydata->hops) mydata->hops = m->data[0] + 1;
}

void setup(void) {
    mydata->hops = kilo_uid == 0 ? 0 : 255;
}

void loop(void) {
    set_color(mydata->hops == 0 ? RGB(3, 0, 0) : RGB(0, 3, 0));
}

int main(void) {
    kilo_init();
    kilo_message_rx = message_rx;
    kilo_message_tx = message_tx;
    SET_CALLBACK(botinfo, botinfo);
    SET_CALLBACK(reset, setup);
    SET_CALLBACK(json_state, json_state);
    SET_CALLBACK(obstacles, 0);
    kilo_start(setup, loop);
    return 0;
}
