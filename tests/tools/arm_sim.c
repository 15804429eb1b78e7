// Runs the arm firmware in simavr (an ATmega328P at 16 MHz) with its UART
// bridged to a pseudo-terminal, and reports the servo pulse widths.
//   arm_sim FIRMWARE.elf WALL_SECONDS
// Prints "pty <path>" once the bridge is up, then
//   "pin <pin> <width_us> <sim_s>"   a width measured on pin 9 (PB1) or 10 (PB2)
//                                    that differs from the last one there;
//   "ocr <pin> <width_us> <sim_s>"   the width Timer1's compare register sets
//                                    for that pin, (OCR1x + 1) ticks of 0.5 us,
//                                    whenever the firmware writes it;
// and "done <sim_s>" when the wall-clock time is over. simavr 1.6 drives the
// pins from the compare registers the timer started with and does not follow
// later writes in fast PWM mode, so the pin widths check the register-to-pulse
// relation at start-up and the register trace checks every command.
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <simavr/avr_ioport.h>
#include <simavr/avr_timer.h>
#include <simavr/avr_uart.h>
#include <simavr/parts/uart_pty.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

static avr_t* avr;
static uint64_t rise[2];
static double last_us[2] = {-1, -1};

static void PinChanged(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  const int k = (int)(intptr_t)param;
  if (value) {
    rise[k] = avr->cycle;
    return;
  }
  if (!rise[k]) return;
  const double us = (double)(avr->cycle - rise[k]) * 1e6 / avr->frequency;
  if (us - last_us[k] > 0.2 || last_us[k] - us > 0.2) {
    // Four decimals: a width is a whole number of 1/16 us cycles, which three
    // would round (1472.3125 printed as 1472.312, 3.008 cycles off).
    printf("pin %d %.4f %.6f\n", k == 0 ? 9 : 10, us, (double)avr->cycle / avr->frequency);
    fflush(stdout);
    last_us[k] = us;
  }
}

static void OcrWritten(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  const int k = (int)(intptr_t)param;
  printf("ocr %d %.3f %.6f\n", k == 0 ? 9 : 10, (value + 1) * 0.5,
         (double)avr->cycle / avr->frequency);
  fflush(stdout);
}

static double Now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: arm_sim FIRMWARE.elf WALL_SECONDS\n");
    return 2;
  }
  elf_firmware_t f = {{0}};
  if (elf_read_firmware(argv[1], &f) != 0) {
    fprintf(stderr, "arm_sim: cannot read %s\n", argv[1]);
    return 1;
  }
  avr = avr_make_mcu_by_name("atmega328p");
  if (!avr) return 1;
  avr_init(avr);
  avr->frequency = 16000000;
  avr->log = 0;
  avr_load_firmware(avr, &f);
  avr->frequency = 16000000;
  // The firmware polls its UART: without this simavr sleeps on every empty poll.
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_POLL_SLEEP;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  uart_pty_t pty;
  uart_pty_init(avr, &pty);
  uart_pty_connect(&pty, '0');
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), PinChanged,
                          (void*)(intptr_t)0);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 2), PinChanged,
                          (void*)(intptr_t)1);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_PWM0),
                          OcrWritten, (void*)(intptr_t)0);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_PWM1),
                          OcrWritten, (void*)(intptr_t)1);
  printf("pty %s\n", pty.pty.slavename);
  fflush(stdout);
  const double end = Now() + atof(argv[2]);
  for (uint64_t n = 0;; ++n) {
    const int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) break;
    if ((n & 0xFFFF) == 0 && Now() > end) break;
  }
  printf("done %.6f\n", (double)avr->cycle / avr->frequency);
  fflush(stdout);
  uart_pty_stop(&pty);
  return 0;
}
