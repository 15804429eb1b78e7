# Builds the arm firmware for an Arduino Uno (ATmega328P, 16 MHz) with Debian's
# gcc-avr and avr-libc:  make        -> arm.elf, arm.hex
#                        make flash PORT=/dev/ttyACM0   (needs avrdude)
MCU ?= atmega328p
F_CPU ?= 16000000UL
BAUD ?= 9600UL
OUT ?= .
CFLAGS = -mmcu=$(MCU) -DF_CPU=$(F_CPU) -DBAUD=$(BAUD) -Os -Wall -Wextra -std=gnu11

all: $(OUT)/arm.hex

$(OUT)/arm.elf: arm.ino main.c
	avr-gcc $(CFLAGS) -x c arm.ino -x none main.c -o $@

$(OUT)/arm.hex: $(OUT)/arm.elf
	avr-objcopy -O ihex -R .eeprom $< $@

flash: $(OUT)/arm.hex
	avrdude -p $(MCU) -c arduino -P $(PORT) -b 115200 -U flash:w:$<:i

clean:
	rm -f $(OUT)/arm.elf $(OUT)/arm.hex

.PHONY: all flash clean
