/* botsseen.c: the study's detection experiment. The bee controller of
 * bee.c, but an uncommitted robot shows how many distinct robots it detected
 * in the last window as a colour: red 0-3, green 4-7, blue 8-11, white 12 or
 * more; dancing robots keep their LED off, so every colour the camera sees is
 * a count. */
#define BOTSSEEN 1
#include "bee.c"
