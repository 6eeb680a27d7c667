/* Reset for the mps2-an386 firmware: the vector table, then copy .data, clear .bss,
 * enable the FPU (before any float instruction), open the semihosting streams, run
 * main and leave QEMU through semihosting's exit. */
#include <stdlib.h>

extern unsigned long data_start, data_end, data_load, bss_start, bss_end, stack_top;
extern int main(void);
extern void initialise_monitor_handles(void);

void reset_handler(void);
void default_handler(void);

void default_handler(void) {
  for (;;) {
  }
}

union vector {
  void *stack;
  void (*handler)(void);
};

/* Initial stack pointer, reset, then the 14 system exceptions. */
__attribute__((section(".vectors"), used)) static const union vector vectors[16] = {
    {.stack = &stack_top},
    {.handler = reset_handler},
    {.handler = default_handler},
    {.handler = default_handler},
    {.handler = default_handler},
    {.handler = default_handler},
    {.handler = default_handler},
    {.handler = 0},
    {.handler = 0},
    {.handler = 0},
    {.handler = 0},
    {.handler = default_handler},
    {.handler = default_handler},
    {.handler = 0},
    {.handler = default_handler},
    {.handler = default_handler}};

void reset_handler(void) {
  volatile unsigned long *cpacr = (volatile unsigned long *)0xE000ED88;
  const unsigned long *from = &data_load;
  unsigned long *to;
  *cpacr |= 0xFUL << 20; /* full access to coprocessors 10 and 11: the FPU */
  __asm volatile("dsb\n\tisb" ::: "memory");
  for (to = &data_start; to < &data_end;) *to++ = *from++;
  for (to = &bss_start; to < &bss_end;) *to++ = 0;
  initialise_monitor_handles();
  exit(main());
}

/* newlib's init and fini arrays call these; nothing to do. */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}
