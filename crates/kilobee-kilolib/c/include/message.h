/* message.h: the Kilobot message, as kilobee's emulator and the kilolib API
 * name it. Written for kilobee from the public kilolib documentation. */
#ifndef KILOBEE_MESSAGE_H
#define KILOBEE_MESSAGE_H

#include <stdint.h>

/* Message types; programs send NORMAL messages. */
typedef enum {
    NORMAL = 0,
} message_type_t;

/* At most 9 payload bytes, a type and a checksum (12 bytes on the wire). */
typedef struct __attribute__((packed)) {
    uint8_t data[9];
    uint8_t type;
    uint16_t crc;
} message_t;

/* CRC-CCITT of data[0..8] and type (reflected polynomial 0x8408, initial
 * value 0xffff, as avr-libc's _crc_ccitt_update): store it in crc before
 * sending. */
uint16_t message_crc(const message_t *msg);

#endif
