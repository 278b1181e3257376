#include <handeye/demo/demo.h>
