/* Memory budget of an STM32F4-class part, placed where QEMU's mps2-an386 has memory:
 * ZBT SSRAM1 at 0x0000_0000 (4 MiB, the code memory the board boots from) and
 * ZBT SSRAM2/3 at 0x2000_0000 (4 MiB). Only 512 KiB and 128 KiB of them are used so
 * that going over the budget fails at link time. build.rs copies this file to OUT_DIR. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

/* The stack sits between the end of .bss (_stack_end) and the end of RAM (_stack_start):
 * keep at least 32 KiB of it (the measured high-water mark is about 20 KiB), so that
 * statics crowding the stack out fail at link time. */
_min_stack = 32K;
ASSERT(_stack_start - _stack_end >= _min_stack, "urplan-firmware: less than 32 KiB of RAM left for the stack; shrink the planner capacities");
