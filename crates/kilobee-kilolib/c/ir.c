/* kilolib's distance calibration tables, kilo_irhigh and kilo_irlow (what
 * kilo_init reads from the robot's EEPROM: its high- and low-gain readings
 * at 14 distances 5 mm apart). kilolib.h does not declare them; a program
 * that names them (extern uint16_t kilo_irhigh[14], kilo_irlow[14]) gets
 * this file linked in, before host.c, so that the tables join the robot's
 * image (each robot its own, filled at boot) and estimate_distance reads
 * them there. A program that does not name them is linked without it: its
 * image, and what a swap copies, stay as small as before, and its robots'
 * tables are kept apart, with their serial sink (kilobee_sink_t). Compiled
 * with host.c's flags. */
#include <stdint.h>

__attribute__((visibility("hidden"), section(".data"))) uint16_t kilo_irhigh[14];
__attribute__((visibility("hidden"), section(".data"))) uint16_t kilo_irlow[14];
