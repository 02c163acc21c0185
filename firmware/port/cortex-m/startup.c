/* Reset and the vector table for a Cortex-M0+: copy .data, clear .bss, run main. */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void systick_handler(void);
void reset_handler(void);

static void default_handler(void) {
  for (;;) {
  }
}

void reset_handler(void) {
  const uint32_t* from = &_sidata;
  for (uint32_t* to = &_sdata; to < &_edata;) *to++ = *from++;
  for (uint32_t* to = &_sbss; to < &_ebss;) *to++ = 0;
  main();
  default_handler();
}

typedef void (*vector)(void);
__attribute__((section(".vectors"), used)) static const vector vectors[16] = {
    (vector)(uintptr_t)&_estack, /* initial stack pointer */
    reset_handler,   default_handler, /* NMI */
    default_handler,                  /* HardFault */
    0, 0, 0, 0, 0, 0, 0,              /* reserved */
    default_handler,                  /* SVCall */
    0, 0,                             /* reserved */
    default_handler,                  /* PendSV */
    systick_handler,
};
