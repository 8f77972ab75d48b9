/* Reset and interrupt vectors: the relay is driven off before anything else runs, and every
 * unexpected interrupt or fault turns it off and waits for the independent watchdog. */
#include <stdint.h>

#include "board_io.h"

extern uint32_t _estack, _sidata, _sdata, _edata, _sbss, _ebss;
int main(void);

void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void USART2_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));

void Reset_Handler(void)
{
    relay_init_off();
    for (uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;)
        *dst++ = *src++;
    for (uint32_t *dst = &_sbss; dst < &_ebss;)
        *dst++ = 0;
    main();
    Default_Handler();
}

void Default_Handler(void)
{
    relay_set(false);
    for (;;) {
    }
}

#define VECTORS (16 + 39) /* Cortex-M4 system vectors, then IRQ 0..38 (USART2 is 38) */

__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[VECTORS] = {
    [0] = (uintptr_t)&_estack,
    [1] = (uintptr_t)Reset_Handler,
    [2] = (uintptr_t)Default_Handler,  /* NMI */
    [3] = (uintptr_t)Default_Handler,  /* HardFault */
    [4] = (uintptr_t)Default_Handler,  /* MemManage */
    [5] = (uintptr_t)Default_Handler,  /* BusFault */
    [6] = (uintptr_t)Default_Handler,  /* UsageFault */
    [11] = (uintptr_t)Default_Handler, /* SVCall */
    [12] = (uintptr_t)Default_Handler, /* DebugMonitor */
    [14] = (uintptr_t)Default_Handler, /* PendSV */
    [15] = (uintptr_t)SysTick_Handler,
    [16 + 38] = (uintptr_t)USART2_IRQHandler,
};
