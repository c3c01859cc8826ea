/* beacon.h: the window number in messages, shared by beacon.c and bee.c.
 * data[2] holds the sender's state (BEACON_STATE for a beacon), data[3..6]
 * its window number, least significant byte first. */
#ifndef ROBOTS_BEACON_H
#define ROBOTS_BEACON_H

#include <stdint.h>

#include <message.h>

#define BEACON_STATE 0xff

static inline void put_window(message_t *m, uint32_t w) {
    m->data[3] = (uint8_t)w;
    m->data[4] = (uint8_t)(w >> 8);
    m->data[5] = (uint8_t)(w >> 16);
    m->data[6] = (uint8_t)(w >> 24);
}

static inline uint32_t get_window(const message_t *m) {
    return (uint32_t)m->data[3] | ((uint32_t)m->data[4] << 8) | ((uint32_t)m->data[5] << 16) |
           ((uint32_t)m->data[6] << 24);
}

/* A beacon's message: its id, BEACON_STATE and window `w`. */
static inline void beacon_message(message_t *m, uint16_t uid, uint32_t w) {
    m->type = NORMAL;
    m->data[0] = (uint8_t)(uid & 0xff);
    m->data[1] = (uint8_t)(uid >> 8);
    m->data[2] = BEACON_STATE;
    put_window(m, w);
    m->crc = message_crc(m);
}

#endif
