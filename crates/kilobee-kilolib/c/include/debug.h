/* debug.h: printing to the serial port, as kilolib's debug.h (its include
 * guard and semantics). With DEBUG defined before the include, debug_init()
 * sets the port up and printf prints to it; in kilobee each robot's output
 * goes to its serial log, one record per line. Without DEBUG both are
 * defined away, as on the robot. */
#ifndef __DEBUG_H__
#define __DEBUG_H__

#ifdef DEBUG

#include <stdio.h>

#ifdef KILOBEE_HOST
#pragma GCC visibility push(hidden)
#endif
void debug_init(void);
#ifdef KILOBEE_HOST
#pragma GCC visibility pop
#endif

#else

#define debug_init()
#define printf(...)

#endif

#endif
