// Entry point for builds without the Arduino core (the Makefile); the Arduino
// IDE supplies its own main() that calls setup() and loop() the same way.
void setup(void);
void loop(void);

int main(void) {
  setup();
  for (;;) loop();
}
