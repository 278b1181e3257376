#include <handeye/cgp/genome.h>
