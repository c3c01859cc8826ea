/* A hop-count gradient from robot 0: every robot broadcasts its distance in
 * hops; on hearing a smaller one it takes that plus one. Deterministic with
 * reliable messages: at rest, robot i in a line ends at i. Also records its
 * first four rand_soft values and a message CRC for the tests. */
#include <kilombo.h>

typedef struct {
    uint8_t hops;
    uint8_t random[4];
    uint8_t heard;
    uint16_t crc;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

static message_t *tx(void) {
    mydata->message.data[0] = mydata->hops;
    mydata->message.crc = message_crc(&mydata->message);
    return &mydata->message;
}

static void rx(message_t *m, distance_measurement_t *d) {
    (void)d;
    mydata->heard = 1;
    if (m->data[0] < 255 && m->data[0] + 1 < mydata->hops) {
        mydata->hops = (uint8_t)(m->data[0] + 1);
    }
}

static void setup(void) {
    for (uint8_t i = 0; i < 4; i++) {
        mydata->random[i] = rand_soft();
    }
    mydata->hops = kilo_uid == 0 ? 0 : 255;
    mydata->message.type = NORMAL;
    for (uint8_t i = 0; i < 9; i++) {
        mydata->message.data[i] = (uint8_t)('1' + i);
    }
    mydata->crc = message_crc(&mydata->message);
    set_motors(0, 0);
}

static void loop(void) {
    set_color(mydata->hops == 0 ? RGB(1, 0, 0) : (mydata->hops & 1 ? RGB(0, 1, 0) : RGB(0, 0, 1)));
}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    kilo_start(setup, loop);
    return 0;
}
