/* still.h: the message of a robot that only says who it is (still.c, and
 * counter.c, which broadcasts as its neighbours do): its id in data[0..1],
 * least significant byte first, and state 0 in data[2] (uncommitted, never
 * BEACON_STATE), the layout of bee.c's messages. */
#ifndef ROBOTS_STILL_H
#define ROBOTS_STILL_H

#include <stdint.h>

#include <message.h>
#include <message_crc.h>

static inline void id_message(message_t *m, uint16_t uid) {
    m->type = NORMAL;
    m->data[0] = (uint8_t)(uid & 0xff);
    m->data[1] = (uint8_t)(uid >> 8);
    for (uint8_t i = 2; i < sizeof m->data; i++) m->data[i] = 0;
    m->crc = message_crc(m);
}

/* The sender's id of a message in that layout. */
static inline uint16_t sender_of(const message_t *m) {
    return (uint16_t)(m->data[0] | ((uint16_t)m->data[1] << 8));
}

#endif
