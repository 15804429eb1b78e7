// depthgrasp two-joint arm: an Arduino Uno (ATmega328P, 16 MHz) drives a
// shoulder and an elbow RC servo from 2-byte packets received over USB serial.
//
// Protocol (9600 baud, 8N1): each packet is two bytes, shoulder then elbow,
// each 0-180 on the Servo library's scale: pulse = 544 us + byte * (2400 -
// 544) / 180 us. The host folds each servo's own calibration into the bytes
// (depthgrasp arm --servo-calibration). A byte above 180 starts a new packet,
// and a first byte left alone for 20-40 ms is dropped, so a lost byte costs
// one packet, not the pairing.
//
// Debian 12 packages no Servo library, so both servos are driven by Timer1's
// hardware PWM as the Servo library does on an Uno: pins 9 (OC1A, shoulder)
// and 10 (OC1B, elbow), fast PWM with TOP = ICR1, 0.5 us ticks, 20 ms period.
// Only avr-libc is used: the same file builds in the Arduino IDE and with the
// Makefile beside it (avr-gcc, no Arduino core).
#include <avr/io.h>
#include <stdint.h>

#ifndef BAUD
#define BAUD 9600UL
#endif

static const uint16_t kUsAt0 = 544, kUsAt180 = 2400;
static const uint16_t kPeriodTicks = 40000;  // 20 ms at 0.5 us per tick

static void SetServo(uint8_t servo, uint8_t byte) {
  const uint32_t us = kUsAt0 + ((uint32_t)(kUsAt180 - kUsAt0) * byte + 90) / 180;
  const uint16_t ticks = (uint16_t)(us * 2);
  if (servo == 0)
    OCR1A = ticks;  // double-buffered: takes effect at the next period
  else
    OCR1B = ticks;
}

void setup() {
  DDRB |= _BV(DDB1) | _BV(DDB2);  // pins 9 and 10
  // TOP and the first pulses are set before the clock starts.
  TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM11);  // non-inverting, mode 14 (fast PWM, TOP ICR1)
  ICR1 = kPeriodTicks - 1;
  SetServo(0, 90);
  SetServo(1, 90);
  TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);  // prescaler 8: 0.5 us ticks
  UBRR0 = (uint16_t)(F_CPU / 16 / BAUD - 1);
  UCSR0A = 0;
  UCSR0B = _BV(RXEN0);
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);  // 8N1
}

void loop() {
  static uint8_t first = 0, have_first = 0, periods = 0, first_period = 0;
  if (TIFR1 & _BV(TOV1)) {  // a 20 ms period ended
    TIFR1 = _BV(TOV1);
    ++periods;
  }
  if (!(UCSR0A & _BV(RXC0))) return;
  const uint8_t error = UCSR0A & (_BV(FE0) | _BV(DOR0));
  const uint8_t b = UDR0;
  if (error || b > 180) {  // framing error, overrun or a resync byte: start over
    have_first = 0;
    return;
  }
  if (have_first && (uint8_t)(periods - first_period) >= 2) have_first = 0;  // stale half packet
  if (!have_first) {
    first = b;
    first_period = periods;
    have_first = 1;
    return;
  }
  SetServo(0, first);
  SetServo(1, b);
  have_first = 0;
}
