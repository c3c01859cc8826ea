/* message_crc.h: the checksum a message must carry, with kilolib's name and
 * include guard. */
#ifndef __MESSAGE_CRC_H__
#define __MESSAGE_CRC_H__

#include <message.h>

#ifdef KILOBEE_HOST
#pragma GCC visibility push(hidden)
#endif
/* CRC-CCITT of data[0..8] and type (reflected polynomial 0x8408, initial
 * value 0xffff, as avr-libc's _crc_ccitt_update): store it in crc before
 * sending; a message whose crc differs is dropped by the receiver. */
uint16_t message_crc(const message_t *msg);

#ifdef KILOBEE_HOST
#pragma GCC visibility pop
#endif

#endif
