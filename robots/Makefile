# Kilobot programs for the robots. Build .hex files against the kilolib you
# have (kilolib is not part of kilobee):
#
#   make KILOLIB=/path/to/kilolib            # bee.hex, botsseen.hex, walk.hex
#   make check                               # objects with kilobee's headers: does it fit?
#
# Needs avr-gcc, avr-libc, avr-objcopy, avr-size (Debian: gcc-avr avr-libc binutils-avr).

PROGRAMS := bee botsseen walk
MCU := atmega328p
CFLAGS := -mmcu=$(MCU) -Os -funsigned-char -funsigned-bitfields -fpack-struct -fshort-enums \
          -fno-common -DF_CPU=8000000 -Wall
KILOBEE_INCLUDE := ../crates/kilobee-kilolib/c/include

all: $(PROGRAMS:%=%.hex)

%.elf: %.c
	@test -n "$(KILOLIB)" || { echo "set KILOLIB to your kilolib checkout (with build/kilolib.a)"; exit 1; }
	avr-gcc $(CFLAGS) -I$(KILOLIB) -I$(KILOBEE_INCLUDE) -o $@ $< $(KILOLIB)/build/kilolib.a

%.hex: %.elf
	avr-objcopy -O ihex -R .eeprom $< $@
	avr-size $<

check: $(PROGRAMS:%=%.o)
	avr-size $^

%.o: %.c
	avr-gcc $(CFLAGS) -I$(KILOBEE_INCLUDE) -c -o $@ $<

clean:
	rm -f *.o *.elf *.hex

.PHONY: all check clean
