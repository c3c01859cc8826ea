/* message.h: the Kilobot message and its types, with kilolib's names,
 * values and include guard (written for kilobee from the public kilolib
 * documentation; a robot build with -I$(KILOLIB) first gets kilolib's own).
 * Types from BOOT (0x80) on are the firmware's system commands: on the robot
 * and in kilobee they never reach the program's message_rx. */
#ifndef __MESSAGES_H__
#define __MESSAGES_H__

#include <stdint.h>

typedef enum {
    NORMAL = 0,
    GPS,
    BOOT = 0x80,
    BOOTPGM_PAGE,
    BOOTPGM_SIZE,
    RESET,
    SLEEP,
    WAKEUP,
    CHARGE,
    VOLTAGE,
    RUN,
    READUID,
    CALIB,
} message_type_t;

/* At most 9 payload bytes, a type and a checksum (12 bytes, with or without
 * -fpack-struct). */
typedef struct {
    uint8_t data[9];
    uint8_t type;
    uint16_t crc;
} message_t;

#endif
