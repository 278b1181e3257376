#include "cgpruntime.h"
