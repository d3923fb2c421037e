/* tests/inputs/plugins/no_entry.c - a shared object without the entry
 * symbol: must be refused, naming the file.  Built as lcem_energy_noentry.so. */
#include <lcem/common.h>

LCEM_EXPORT int not_an_lcem_plugin(void);
int not_an_lcem_plugin(void) { return 42; }
